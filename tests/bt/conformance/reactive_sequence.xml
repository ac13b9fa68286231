<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: reactive sequence; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="ticks := 0"/>
      <ReactiveSequence>
        <Script code="ticks += 1"/>
        <Sleep msec="10"/>
      </ReactiveSequence>
    </Sequence>
  </BehaviorTree>
</root>
