<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: switch4; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="v := 4"/>
      <Switch4 variable="{v}" case_1="1" case_2="2" case_3="3" case_4="4">
        <Script code="r := 1"/>
        <Script code="r := 2"/>
        <Script code="r := 3"/>
        <Script code="r := 4"/>
        <Script code="r := 0"/>
      </Switch4>
    </Sequence>
  </BehaviorTree>
</root>
