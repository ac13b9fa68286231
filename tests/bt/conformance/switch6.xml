<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: switch6; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="v := 5"/>
      <Switch6 variable="{v}" case_1="1" case_2="2" case_3="3" case_4="4" case_5="5" case_6="6">
        <Script code="r := 1"/>
        <Script code="r := 2"/>
        <Script code="r := 3"/>
        <Script code="r := 4"/>
        <Script code="r := 5"/>
        <Script code="r := 6"/>
        <Script code="r := 0"/>
      </Switch6>
    </Sequence>
  </BehaviorTree>
</root>
