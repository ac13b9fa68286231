<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: delay; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="x := 0"/>
      <Delay delay_msec="20"><Script code="x := 1"/></Delay>
    </Sequence>
  </BehaviorTree>
</root>
