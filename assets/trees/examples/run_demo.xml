<?xml version="1.0"?>
<!-- For `evbsort tree run`: timers on the tree clock, loops, scripts and subtrees. It ends with
     SUCCESS and count=3, total=6, timed_out=1, label='done' (as in BehaviorTree.CPP 4.x). -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="count := 0; total := 0; timed_out := 0"/>
      <Repeat num_cycles="3">
        <Sequence>
          <Delay delay_msec="100"><Script code="count += 1"/></Delay>
          <SubTree ID="Add" amount="{count}" sum="{total}"/>
        </Sequence>
      </Repeat>
      <ForceSuccess>
        <Timeout msec="50" _onFailure="timed_out := 1">
          <Sleep msec="200"/>
        </Timeout>
      </ForceSuccess>
      <SetBlackboard value="done" output_key="label"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Add">
    <Script code="sum += amount"/>
  </BehaviorTree>
</root>
