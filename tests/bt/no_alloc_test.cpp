// A tick of a tree whose leaves do nothing must not allocate: counted with a replaced global
// operator new (this binary only).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "bt/factory.h"
#include "bt/observer.h"

namespace {
std::atomic<long> g_allocations{0};
}

// Under AddressSanitizer the allocator is ASan's own: do not replace it (the tests skip).
#if defined(__SANITIZE_ADDRESS__)
#define EVB_COUNT_ALLOCATIONS 0
#else
#define EVB_COUNT_ALLOCATIONS 1
#endif

#if EVB_COUNT_ALLOCATIONS
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace evb::bt {
namespace {

const char* kTree = R"(<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Fallback><AlwaysFailure/><Inverter><AlwaysFailure/></Inverter></Fallback>
      <Parallel success_count="-1" failure_count="2"><AlwaysSuccess/><ForceSuccess><AlwaysFailure/></ForceSuccess></Parallel>
      <ParallelAll max_failures="2"><AlwaysSuccess/><AlwaysFailure/></ParallelAll>
      <ReactiveSequence><AlwaysSuccess/><AlwaysSuccess/></ReactiveSequence>
      <ReactiveFallback><AlwaysFailure/><AlwaysSuccess/></ReactiveFallback>
      <IfThenElse><AlwaysSuccess/><AlwaysSuccess/><AlwaysFailure/></IfThenElse>
      <WhileDoElse><AlwaysFailure/><AlwaysFailure/><AlwaysSuccess/></WhileDoElse>
      <SubTree ID="Sub" value="{v}"/>
      <Repeat num_cycles="3"><AlwaysSuccess/></Repeat>
      <RetryUntilSuccessful num_attempts="2"><AlwaysSuccess/></RetryUntilSuccessful>
      <Timeout msec="100"><AlwaysSuccess/></Timeout>
      <RunOnce then_skip="false"><AlwaysSuccess/></RunOnce>
      <ScriptCondition code="v &gt; -1 &amp;&amp; v * 2 &gt;= 0"/>
      <Script code="v += 1; w := v &gt; 5 ? 1 : 0"/>
      <AlwaysSuccess _skipIf="v &lt; 0"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Sub"><SequenceWithMemory><AlwaysSuccess/><ForceSuccess><AlwaysFailure/></ForceSuccess></SequenceWithMemory></BehaviorTree>
</root>)";

TEST(NoAllocation, TickOfBuiltinTreeDoesNotAllocate) {
  if (!EVB_COUNT_ALLOCATIONS) GTEST_SKIP() << "allocation counting is off under ASan";
  Factory factory;
  Blackboard::Ptr bb = Blackboard::create();
  bb->set("v", 0);
  Tree tree = factory.createTreeFromText(kTree, bb);
  // Every node answers SUCCESS, so each root tick visits the whole tree (scripts included).
  ASSERT_EQ(tree.tickOnce(), NodeStatus::kSuccess);
  for (int warm = 0; warm < 3; ++warm) tree.tickOnce();
  const long before = g_allocations.load();
  const std::uint64_t ticks_before = tree.context()->tick_count;
  for (int i = 0; i < 100; ++i) tree.tickOnce();
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0) << "allocations during 100 root ticks";
  EXPECT_GT(tree.context()->tick_count - ticks_before, 100u * 40u);
  EXPECT_EQ(bb->get<int>("v"), 104);  // the Script ran at every tick
}

TEST(NoAllocation, TickWithAnObserverThatStoresNothingDoesNotAllocate) {
  if (!EVB_COUNT_ALLOCATIONS) GTEST_SKIP() << "allocation counting is off under ASan";
  struct Counter : StatusObserver {
    long changes = 0;
    void onStatusChange(const StatusChange&) override { ++changes; }
  };
  Factory factory;
  Tree tree = factory.createTreeFromText(
      R"(<root BTCPP_format="4"><BehaviorTree ID="M"><Sequence><AlwaysSuccess/><Inverter><AlwaysFailure/></Inverter></Sequence></BehaviorTree></root>)");
  Counter counter;
  tree.addObserver(&counter);
  tree.tickOnce();
  const long before = g_allocations.load();
  for (int i = 0; i < 100; ++i) tree.tickOnce();
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_EQ(counter.changes, 101 * 10);  // 10 status changes per root tick
}

}  // namespace
}  // namespace evb::bt
