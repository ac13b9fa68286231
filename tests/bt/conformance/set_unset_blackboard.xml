<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: set unset blackboard; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <SetBlackboard value="42" output_key="a"/>
      <SetBlackboard value="{a}" output_key="b"/>
      <Script code="c := 1"/>
      <UnsetBlackboard key="c"/>
    </Sequence>
  </BehaviorTree>
</root>
