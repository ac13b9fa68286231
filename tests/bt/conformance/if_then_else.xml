<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: if then else; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <IfThenElse>
      <ScriptCondition code="1 &gt; 2"/>
      <Script code="r := 'then'"/>
      <Script code="r := 'else'"/>
    </IfThenElse>
  </BehaviorTree>
</root>
