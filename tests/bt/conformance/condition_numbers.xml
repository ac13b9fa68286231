<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: condition numbers; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="one := 1; half := 0.5; zero := 0"/>
      <ScriptCondition code="one"/>
      <ScriptCondition code="half"/>
      <Inverter><ScriptCondition code="zero"/></Inverter>
    </Sequence>
  </BehaviorTree>
</root>
