// Typed ports: literals, defaults, blackboard entries, our own types, enums, SubTree remapping.
#include <gtest/gtest.h>

#include "tests/bt/test_nodes.h"

namespace evb::bt {
namespace {

struct Point2 {
  double x = 0.0;
  double y = 0.0;
};
enum class Color { kRed = 0, kGreen = 1 };

}  // namespace

template <>
struct Convert<Point2> {
  static constexpr bool kAvailable = true;
  static Point2 fromString(std::string_view text) {
    const auto parts = detail::splitList(text);
    if (parts.size() != 2) throw BtError("'" + std::string(text) + "' is not 'x;y'");
    return {detail::parseDouble(parts[0]), detail::parseDouble(parts[1])};
  }
  static std::string toString(const Point2& p) {
    return detail::formatDouble(p.x) + ";" + detail::formatDouble(p.y);
  }
};

namespace {

// Reads every kind of port and writes the sum of the point to an output.
class PortUser : public SyncActionNode {
 public:
  PortUser(const std::string& name, const NodeConfig& config) : SyncActionNode(name, config) {}
  static PortsList providedPorts() {
    return {InputPort<Point2>("point"),
            InputPort<int>("count", 3, "a count"),
            InputPort<Color>("color", Color::kRed, "a colour"),
            InputPort<double>("gain", "{default_gain}", "from the blackboard by default"),
            OutputPort<double>("sum"),
            OutputPort<Point2>("echo")};
  }
  static inline Point2 last_point;
  static inline int last_count = 0;
  static inline Color last_color = Color::kRed;
  static inline double last_gain = 0.0;

 protected:
  NodeStatus tick() override {
    last_point = getInput<Point2>("point").value();
    last_count = getInput<int>("count").value();
    last_color = getInput<Color>("color").value();
    last_gain = getInput<double>("gain").value_or(-1.0);
    setOutput("sum", last_point.x + last_point.y);
    setOutput("echo", last_point);
    return NodeStatus::kSuccess;
  }
};

class PortsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    factory->registerNodeType<PortUser>("PortUser");
    factory->registerScriptingEnum("GREEN", 1);
  }
  Tree make(const std::string& body) { return factory->createTreeFromText(testing::doc(body), bb); }
  testing::Recorder rec;
  std::unique_ptr<Factory> factory = testing::makeFactory(rec);
  Blackboard::Ptr bb = Blackboard::create();
};

TEST_F(PortsTest, LiteralsDefaultsAndOutputs) {
  bb->set("default_gain", 0.25);
  Tree t = make(R"(<PortUser point="1.5;2" sum="{s}" echo="{e}"/>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_DOUBLE_EQ(PortUser::last_point.x, 1.5);
  EXPECT_DOUBLE_EQ(PortUser::last_point.y, 2.0);
  EXPECT_EQ(PortUser::last_count, 3);
  EXPECT_EQ(PortUser::last_color, Color::kRed);
  EXPECT_DOUBLE_EQ(PortUser::last_gain, 0.25);
  EXPECT_DOUBLE_EQ(*bb->get<double>("s"), 3.5);
  EXPECT_DOUBLE_EQ(bb->get<Point2>("e")->y, 2.0);  // our own type, stored as itself
}

TEST_F(PortsTest, EnumsFromScriptingNamesOrNumbers) {
  Tree t = make(R"(<PortUser point="0;0" color="GREEN"/>)");
  t.tickOnce();
  EXPECT_EQ(PortUser::last_color, Color::kGreen);
  Tree u = make(R"(<PortUser point="0;0" color="0"/>)");
  u.tickOnce();
  EXPECT_EQ(PortUser::last_color, Color::kRed);
}

TEST_F(PortsTest, BlackboardTextConvertsWithTheTypesConverter) {
  bb->set("p", "4;5");
  bb->set("n", "12");
  Tree t = make(R"(<PortUser point="{p}" count="{n}"/>)");
  t.tickOnce();
  EXPECT_DOUBLE_EQ(PortUser::last_point.x, 4.0);
  EXPECT_EQ(PortUser::last_count, 12);
  EXPECT_DOUBLE_EQ(PortUser::last_gain, -1.0);  // default_gain is not set
  bb->set("n", "twelve");
  EXPECT_THROW(t.tickOnce(), BtError);
}

TEST_F(PortsTest, ResultCarriesTheReason) {
  Tree t = make(R"(<PortUser point="{unset}"/>)");
  const Result<Point2> r = t.rootNode()->getInput<Point2>("point");
  EXPECT_FALSE(r);
  EXPECT_NE(r.error().find("unset"), std::string::npos) << r.error();
  EXPECT_FALSE(t.rootNode()->getInput<int>("nope"));
}

const char* kSubtrees = R"(
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <SubTree ID="Sub" target="{goal}" fixed="hello" result="{res}"/>
      <SubTree ID="Auto" _autoremap="true"/>
      <SubTree ID="Closed"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Sub">
    <Sequence><Script code="result := target .. fixed; local := 1"/></Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Auto">
    <Script code="v := goal .. '!'; _private := 1"/>
  </BehaviorTree>
  <BehaviorTree ID="Closed">
    <Script code="w := 1; @root_key := 2"/>
  </BehaviorTree>
</root>)";

TEST_F(PortsTest, SubTreeRemappingAutoremapAndIsolation) {
  bb->set("goal", "kitchen");
  Tree t = factory->createTreeFromText(kSubtrees, bb);
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(bb->get<std::string>("res"), "kitchenhello");
  EXPECT_EQ(bb->get<std::string>("v"), "kitchen!");
  EXPECT_EQ(bb->get<int>("root_key"), 2);
  EXPECT_EQ(bb->getEntry("local"), nullptr);
  EXPECT_EQ(bb->getEntry("_private"), nullptr);
  EXPECT_EQ(bb->getEntry("w"), nullptr);
  ASSERT_EQ(t.subtrees().size(), 4u);
  EXPECT_EQ(t.subtrees()[1].blackboard->get<int>("local"), 1);
  EXPECT_EQ(t.subtrees()[1].blackboard->get<std::string>("fixed"), "hello");
}

}  // namespace
}  // namespace evb::bt

namespace evb::bt {
namespace {

TEST_F(PortsTest, TextWrittenIntoATypedEntryIsConverted) {
  Tree t = make(R"(<Sequence><SetBlackboard value="7" output_key="n"/><Script code="p = '1;2'"/>
                   <PortUser point="{p}" count="{n}"/></Sequence>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(bb->getEntry("n")->value.kind(), Any::Kind::kInt);  // typed by the int port
  EXPECT_EQ(PortUser::last_count, 7);
  EXPECT_DOUBLE_EQ(bb->get<Point2>("p")->y, 2.0);  // stored as a Point2, not as text
  EXPECT_EQ(bb->getEntry("p")->value.kind(), Any::Kind::kOther);
}

}  // namespace
}  // namespace evb::bt

namespace evb::bt {
namespace {

TEST_F(PortsTest, SubTreeLiteralsKeepTheirNumericType) {
  Tree t = factory->createTreeFromText(R"(<root BTCPP_format="4" main_tree_to_execute="Main">
    <BehaviorTree ID="Main">
      <SubTree ID="Types" i="42" d="3.14" e="1e3" s="hello" l="1;2;3" p="+5"/>
    </BehaviorTree>
    <BehaviorTree ID="Types"><AlwaysSuccess/></BehaviorTree></root>)");
  const Blackboard::Ptr sub = t.subtrees()[1].blackboard;
  EXPECT_EQ(sub->getEntry("i")->value.kind(), Any::Kind::kInt);
  EXPECT_EQ(sub->getEntry("d")->value.kind(), Any::Kind::kDouble);
  EXPECT_DOUBLE_EQ(*sub->get<double>("e"), 1000.0);
  for (const char* text : {"s", "l", "p"}) {
    EXPECT_EQ(sub->getEntry(text)->value.kind(), Any::Kind::kString) << text;
  }
}

// The <TreeNodesModel> of a subtree may be in another registered document than its uses.
TEST_F(PortsTest, SubTreeModelDefaultsAndMandatoryPortsFromAnotherDocument) {
  factory->registerBehaviorTreeFromText(R"(<root BTCPP_format="4">
    <TreeNodesModel><SubTree ID="Add">
      <input_port name="a" default="40"/><input_port name="b"/>
      <output_port name="sum" default="{total}"/>
    </SubTree></TreeNodesModel>
    <BehaviorTree ID="Add"><Script code="sum := a + b"/></BehaviorTree></root>)");
  Tree t = make(R"(<SubTree ID="Add" b="2"/>)");
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_DOUBLE_EQ(*bb->get<double>("total"), 42.0);
  try {
    make(R"(<SubTree ID="Add"/>)");
    FAIL() << "a mandatory model port that is not remapped must not load";
  } catch (const BtError& e) {
    EXPECT_NE(std::string(e.what()).find("'b' without a default"), std::string::npos) << e.what();
  }
  Tree autoremapped = make(R"(<Sequence><Script code="a := 1; b := 2"/>
    <SubTree ID="Add" _autoremap="true"/></Sequence>)");  // the model is not used
  EXPECT_EQ(autoremapped.tickOnce(), NodeStatus::kSuccess);
  EXPECT_DOUBLE_EQ(*bb->get<double>("sum"), 3.0);
}

}  // namespace
}  // namespace evb::bt
