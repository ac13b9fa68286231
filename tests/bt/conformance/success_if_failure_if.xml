<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: success if failure if; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="x := 1"/>
      <AlwaysFailure _successIf="x == 1"/>
      <Script code="y := 1"/>
      <AlwaysSuccess _failureIf="x == 1"/>
      <Script code="y := 2"/>
    </Sequence>
  </BehaviorTree>
</root>
