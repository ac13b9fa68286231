// XML: both forms, several trees, every kind of error (with file and line), round trip, models.
#include "bt/xml.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/bt/child_process.h"
#include "tests/bt/test_nodes.h"

namespace evb::bt {
namespace {

class XmlTest : public ::testing::Test {
 protected:
  // The diagnostics of building `xml` (empty if it builds).
  std::vector<Diagnostic> errorsOf(const std::string& xml) {
    try {
      factory->createTreeFromText(xml, nullptr, "t.xml");
    } catch (const BtError& e) {
      return e.diagnostics();
    }
    return {};
  }
  // Expects exactly one diagnostic, on `line`, whose message contains `text`.
  void expectError(const std::string& xml, int line, const std::string& text) {
    const auto errors = errorsOf(xml);
    ASSERT_EQ(errors.size(), 1u) << xml;
    EXPECT_EQ(errors[0].file, "t.xml");
    EXPECT_EQ(errors[0].line, line) << errors[0].toString();
    EXPECT_NE(errors[0].message.find(text), std::string::npos) << errors[0].toString();
  }
  testing::Recorder rec;
  std::unique_ptr<Factory> factory = testing::makeFactory(rec);
};

std::string v4(const std::string& body) {
  return "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n" + body +
         "\n</BehaviorTree>\n</root>";
}

TEST_F(XmlTest, CompactAndExplicitFormsBuildTheSameTree) {
  Tree a = factory->createTreeFromText(
      v4("<Sequence><AlwaysSuccess/><Inverter><AlwaysFailure/></Inverter></Sequence>"));
  Tree b = factory->createTreeFromText(v4(R"(<Control ID="Sequence"><Action ID="AlwaysSuccess"/>
      <Decorator ID="Inverter"><Action ID="AlwaysFailure"/></Decorator></Control>)"));
  EXPECT_EQ(printTree(a), printTree(b));
  EXPECT_EQ(a.nodes().size(), 4u);
  EXPECT_EQ(b.tickOnce(), NodeStatus::kSuccess);
}

TEST_F(XmlTest, MainTreeToExecuteChoosesAmongSeveralTrees) {
  const std::string xml = R"(<root BTCPP_format="4" main_tree_to_execute="B">
    <BehaviorTree ID="A"><AlwaysFailure/></BehaviorTree>
    <BehaviorTree ID="B"><AlwaysSuccess/></BehaviorTree>
    <TreeNodesModel><Action ID="Whatever"/></TreeNodesModel></root>)";
  EXPECT_EQ(factory->createTreeFromText(xml).tickOnce(), NodeStatus::kSuccess);
  const auto errors =
      errorsOf(R"(<root BTCPP_format="4"><BehaviorTree ID="A"><AlwaysFailure/></BehaviorTree>
    <BehaviorTree ID="B"><AlwaysSuccess/></BehaviorTree></root>)");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].message.find("main_tree_to_execute"), std::string::npos);
}

TEST_F(XmlTest, RegisteredTreesAreReusableBySubTrees) {
  factory->registerBehaviorTreeFromText(
      R"(<root BTCPP_format="4"><BehaviorTree ID="Lib"><AlwaysSuccess/></BehaviorTree></root>)");
  Tree t = factory->createTreeFromText(v4(R"(<SubTree ID="Lib"/>)"));
  EXPECT_EQ(t.tickOnce(), NodeStatus::kSuccess);
  EXPECT_EQ(factory->createTree("Lib").tickOnce(), NodeStatus::kSuccess);
}

TEST_F(XmlTest, UnknownNodeId) {
  expectError(v4("<Sequence>\n<Bogus/></Sequence>"), 4, "unknown node ID 'Bogus'");
}

TEST_F(XmlTest, UnknownPort) {
  expectError(v4("<Repeat num_cycles=\"2\" cycles=\"3\"><AlwaysSuccess/></Repeat>"), 3,
              "unknown port 'cycles'");
}

TEST_F(XmlTest, MissingPort) {
  expectError(v4("<Repeat><AlwaysSuccess/></Repeat>"), 3,
              "missing required input port 'num_cycles'");
}

TEST_F(XmlTest, ValueThatDoesNotConvert) {
  expectError(v4("<Sequence>\n\n<Timeout msec=\"soon\"><AlwaysSuccess/></Timeout></Sequence>"), 5,
              "'soon' does not convert");
  expectError(v4("<Step answers=\"SUCCESS;MAYBE\"/>"), 3, "does not convert");
}

TEST_F(XmlTest, SubTreeThatDoesNotExist) {
  expectError(v4("<SubTree ID=\"Nowhere\"/>"), 3, "the SubTree 'Nowhere' does not exist");
}

TEST_F(XmlTest, RecursiveSubTrees) {
  const std::string xml =
      "<root BTCPP_format=\"4\" main_tree_to_execute=\"A\">\n"
      "<BehaviorTree ID=\"A\"><SubTree ID=\"B\"/></BehaviorTree>\n"
      "<BehaviorTree ID=\"B\"><Sequence><SubTree ID=\"A\"/></Sequence></BehaviorTree>\n"
      "</root>";
  expectError(xml, 3, "recursive SubTree: A -> B -> A");
}

TEST_F(XmlTest, LeafWithChildren) {
  expectError(v4("<AlwaysSuccess><AlwaysFailure/></AlwaysSuccess>"), 3, "leaf node");
}

TEST_F(XmlTest, DecoratorWithTwoChildrenAndEmptyControl) {
  expectError(v4("<Inverter><AlwaysSuccess/><AlwaysSuccess/></Inverter>"), 3, "exactly one child");
  expectError(v4("<Sequence/>"), 3, "at least one child");
}

TEST_F(XmlTest, FileThatIsNotVersion4) {
  expectError("<root>\n<BehaviorTree ID=\"M\"><AlwaysSuccess/></BehaviorTree></root>", 1,
              "not a BehaviorTree.CPP v4 file");
  expectError(
      "<root BTCPP_format=\"3\"><BehaviorTree ID=\"M\"><AlwaysSuccess/></BehaviorTree></root>", 1,
      "BTCPP_format=\"3\"");
}

TEST_F(XmlTest, MalformedXmlAndScriptErrors) {
  expectError(
      "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"M\">\n<Sequence>\n</BehaviorTree></root>", 3,
      "malformed XML");
  expectError(v4("<AlwaysSuccess _skipIf=\"x ==\"/>"), 3, "_skipIf");
  expectError(v4("<Script code=\"a := := 1\"/>"), 3, "column");
}

TEST_F(XmlTest, EveryErrorOfAFileIsReported) {
  const auto errors =
      errorsOf(v4("<Sequence>\n<Bogus/>\n<Repeat><AlwaysSuccess/></Repeat>\n"
                  "<Inverter><Nope/></Inverter>\n</Sequence>"));
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_EQ(errors[0].line, 4);
  EXPECT_EQ(errors[1].line, 5);
  EXPECT_EQ(errors[2].line, 6);
}

TEST_F(XmlTest, MissingFileIsAnErrorNotACrash) {
  EXPECT_THROW(factory->createTreeFromFile("/nonexistent/tree.xml"), BtError);
  const auto errors = factory->validateFile("/nonexistent/tree.xml");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].file, "/nonexistent/tree.xml");
}

TEST_F(XmlTest, ValidateChecksDefinitionsTheMainTreeDoesNotUse) {
  std::string summary;
  auto errors = factory->validateText(R"(<root BTCPP_format="4" main_tree_to_execute="A">
    <BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree>
    <BehaviorTree ID="Unused"><Bogus/></BehaviorTree></root>)",
                                      "t.xml", &summary);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].line, 3);
  errors = factory->validateText(v4("<AlwaysSuccess/>"), "ok.xml", &summary);
  EXPECT_TRUE(errors.empty());
  EXPECT_NE(summary.find("1 nodes"), std::string::npos) << summary;
}

const char* kRich = R"(<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence name="top">
      <Script code="x := 1"/>
      <Control ID="Fallback">
        <Step answers="FAILURE" _skipIf="x == 2" _onFailure="y := 1"/>
        <SubTree ID="Sub" goal="{x}" name="sub1"/>
      </Control>
      <Repeat num_cycles="2"><SubTree ID="Sub" goal="3"/></Repeat>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Sub">
    <Parallel success_count="-1"><AlwaysSuccess/><ScriptCondition code="goal &gt;= 1"/></Parallel>
  </BehaviorTree>
</root>)";

TEST_F(XmlTest, WriteBackReadsAsTheSameTree) {
  Tree t = factory->createTreeFromText(kRich);
  const std::string once = writeTreeToXml(t);
  Tree u = factory->createTreeFromText(once);
  EXPECT_EQ(writeTreeToXml(u), once);
  EXPECT_EQ(printTree(u), printTree(t));
  EXPECT_EQ(u.nodes().size(), t.nodes().size());
  EXPECT_NE(once.find("<Fallback>"), std::string::npos);  // explicit form written compact
  EXPECT_NE(once.find("_onFailure=\"y := 1\""), std::string::npos);
  EXPECT_EQ(once.find("ID=\"Sub\">", once.find("ID=\"Sub\">") + 1), std::string::npos)
      << "each definition once";
  EXPECT_EQ(t.tickOnce(), u.tickOnce());
}

TEST_F(XmlTest, TreeNodesModelListsRegisteredNodesAndPorts) {
  const std::string all = writeTreeNodesModelXml(*factory, true);
  EXPECT_NE(all.find("<Action ID=\"Step\">"), std::string::npos);
  EXPECT_NE(all.find("<input_port name=\"answers\""), std::string::npos);
  EXPECT_NE(all.find("<Decorator ID=\"Repeat\">"), std::string::npos);
  EXPECT_NE(all.find("<Control ID=\"Parallel\">"), std::string::npos);
  EXPECT_NE(all.find("name=\"success_count\" type=\"int\" default=\"-1\""), std::string::npos)
      << all;
  const std::string mine = writeTreeNodesModelXml(*factory, false);
  EXPECT_EQ(mine.find("Repeat"), std::string::npos);
  EXPECT_NE(mine.find("Worker"), std::string::npos);
  // An editor's file with this model still loads.
  EXPECT_NO_THROW(factory->registerBehaviorTreeFromText(mine));
}

TEST_F(XmlTest, ExampleFilesValidate) {
  for (const char* name : {"sort_cycle.xml", "bench_1000.xml", "run_demo.xml"}) {
    const std::string path = std::string(EVB_SOURCE_ROOT) + "/assets/trees/examples/" + name;
    std::string summary;
    const auto errors = factory->validateFile(path, &summary);
    EXPECT_TRUE(errors.empty()) << path << ": " << (errors.empty() ? "" : errors[0].toString());
  }
}

}  // namespace
}  // namespace evb::bt

namespace evb::bt {
namespace {

std::string readText(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST_F(XmlTest, BrokenFilesNeverCrash) {
  // Deterministic mutations of the example files: byte flips, cuts and insertions.
  std::vector<std::string> seeds;
  for (const char* name : {"sort_cycle.xml", "run_demo.xml"}) {
    seeds.push_back(readText(std::string(EVB_SOURCE_ROOT) + "/assets/trees/examples/" + name));
  }
  const std::string alphabet = "<>/=\"{}' ;:-+*&!?()0123456789abcxyzID_";
  std::uint64_t state = 12345;
  auto next = [&state] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<std::size_t>(state >> 33);
  };
  int rejected = 0;
  for (int i = 0; i < 400; ++i) {
    std::string text = seeds[static_cast<std::size_t>(i) % seeds.size()];
    const int edits = 1 + static_cast<int>(next() % 4);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = next() % text.size();
      switch (next() % 3) {
        case 0:
          text[at] = alphabet[next() % alphabet.size()];
          break;
        case 1:
          text.erase(at, 1 + next() % 20);
          break;
        default:
          text.insert(at, 1, alphabet[next() % alphabet.size()]);
      }
      if (text.empty()) text = "<";
    }
    std::vector<Diagnostic> errors;
    EXPECT_NO_THROW(errors = factory->validateText(text, "fuzz.xml"));
    if (errors.empty()) {
      // A mutated file that is still valid must also build and run without crashing.
      try {
        Tree t = factory->createTreeFromText(text);
        t.runToCompletion(50);
      } catch (const BtError&) {
        // a runtime error (a script on a missing key, ...) is a fine outcome
      }
    } else {
      ++rejected;
      for (const Diagnostic& d : errors) EXPECT_FALSE(d.message.empty());
    }
  }
  EXPECT_GT(rejected, 200);
}

}  // namespace
}  // namespace evb::bt

namespace evb::bt {
namespace {

TEST_F(XmlTest, IncludeLoadsTreesRelativeToTheFile) {
  const std::string dir = ::testing::TempDir();
  {
    std::ofstream lib(dir + "/evb_bt_lib.xml");
    lib << R"(<root BTCPP_format="4"><BehaviorTree ID="Lib"><AlwaysSuccess/></BehaviorTree></root>)";
    std::ofstream main(dir + "/evb_bt_main.xml");
    main << R"(<root BTCPP_format="4" main_tree_to_execute="Main"><include path="evb_bt_lib.xml"/>
      <BehaviorTree ID="Main"><SubTree ID="Lib"/></BehaviorTree></root>)";
    std::ofstream bad(dir + "/evb_bt_bad.xml");
    bad << R"(<root BTCPP_format="4" main_tree_to_execute="Main"><include path="missing.xml"/>
      <BehaviorTree ID="Main"><AlwaysSuccess/></BehaviorTree></root>)";
  }
  EXPECT_EQ(factory->createTreeFromFile(dir + "/evb_bt_main.xml").tickOnce(), NodeStatus::kSuccess);
  const auto errors = factory->validateFile(dir + "/evb_bt_bad.xml");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].message.find("missing.xml"), std::string::npos);
}

}  // namespace
}  // namespace evb::bt

namespace evb::bt {
namespace {

// Hostile-input probe row 7 through the loader: the parse error of a too deeply nested script
// names the limit, the column in the script and the XML line (it was a SIGSEGV).
TEST_F(XmlTest, DeeplyNestedScriptIsReportedWithItsLine) {
  const std::string parens(5000, '(');
  const std::string closing(5000, ')');
  for (const std::string& node :
       {"<Script code=\"x := " + parens + "1" + closing + "\"/>",
        "<AlwaysSuccess _skipIf=\"" + std::string(20000, '-') + "1\"/>"}) {
    const std::string xml = v4(node);
    const testing::ChildOutcome outcome = testing::runInChild([this, &xml] {
      const auto errors = factory->validateText(xml, "t.xml");
      return errors.size() == 1 && errors[0].line == 3 &&
             errors[0].message.find("256") != std::string::npos;
    });
    ASSERT_TRUE(outcome.exited && outcome.code == 0) << outcome.describe();
  }
  expectError(v4("<Script code=\"x := " + parens + "1" + closing + "\"/>"), 3,
              "column 261: the script nests more than 256 levels");
}

// Hostile-input probe row 8: <include path="/dev/zero"/> read forever (and filled the memory).
// Tree files and included files must be regular files of at most 16 MiB.
TEST_F(XmlTest, IncludeOfADeviceDirectoryOrHugeFileIsRefused) {
  const std::string dir = ::testing::TempDir();
  const std::string huge = dir + "/evb_bt_huge.xml";
  {
    std::ofstream out(huge);
    out << R"(<root BTCPP_format="4"><BehaviorTree ID="Huge"><AlwaysSuccess/></BehaviorTree></root>)";
  }
  std::filesystem::resize_file(huge, (std::uintmax_t{16} << 20) + 1);  // sparse: cheap
  EXPECT_EQ(Factory::kMaxFileBytes, std::size_t{16} << 20);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"/dev/zero", "not a regular file"},
      {dir, "not a regular file"},
      {huge, "larger than 16 MiB"},
  };
  for (const auto& [path, reason] : cases) {
    const std::string xml =
        "<root BTCPP_format=\"4\">\n<include path=\"" + path +
        "\"/>\n<BehaviorTree ID=\"Main\"><AlwaysSuccess/></BehaviorTree></root>";
    const testing::ChildOutcome outcome = testing::runInChild(
        [this, &xml] { return !factory->validateText(xml, "t.xml").empty(); }, 10);
    ASSERT_TRUE(outcome.exited && outcome.code == 0) << outcome.describe() << " for " << path;
    const auto errors = factory->validateText(xml, "t.xml");
    ASSERT_EQ(errors.size(), 1u) << path;
    EXPECT_EQ(errors[0].file, "t.xml");
    EXPECT_EQ(errors[0].line, 2);
    EXPECT_NE(errors[0].message.find("'" + path + "'"), std::string::npos) << errors[0].toString();
    EXPECT_NE(errors[0].message.find(reason), std::string::npos) << errors[0].toString();
    // Loading such a file directly is refused the same way.
    const auto direct = factory->validateFile(path);
    ASSERT_EQ(direct.size(), 1u) << path;
    EXPECT_EQ(direct[0].file, path);
    EXPECT_NE(direct[0].message.find(reason), std::string::npos) << direct[0].toString();
    EXPECT_THROW(factory->createTreeFromFile(path), BtError);
  }
  std::filesystem::remove(huge);
}

}  // namespace
}  // namespace evb::bt
