<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: unset then read; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="a := 1"/>
      <UnsetBlackboard key="a"/>
      <ScriptCondition code="a == 1"/>
    </Sequence>
  </BehaviorTree>
</root>
