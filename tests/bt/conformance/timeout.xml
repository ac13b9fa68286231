<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: timeout; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="h := 0"/>
      <Timeout msec="10"><Sleep msec="100" _onHalted="h := 1"/></Timeout>
    </Sequence>
  </BehaviorTree>
</root>
