<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: while do else; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <WhileDoElse>
      <ScriptCondition code="true"/>
      <Script code="r := 'do'"/>
      <Script code="r := 'else'"/>
    </WhileDoElse>
  </BehaviorTree>
</root>
