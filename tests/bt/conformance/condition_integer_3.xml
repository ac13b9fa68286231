<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: condition integer 3; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="x := 3"/>
      <ScriptCondition code="x"/>
    </Sequence>
  </BehaviorTree>
</root>
