<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: switch5; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="v := 'c'"/>
      <Switch5 variable="{v}" case_1="a" case_2="b" case_3="c" case_4="d" case_5="e">
        <Script code="r := 1"/>
        <Script code="r := 2"/>
        <Script code="r := 3"/>
        <Script code="r := 4"/>
        <Script code="r := 5"/>
        <Script code="r := 0"/>
      </Switch5>
    </Sequence>
  </BehaviorTree>
</root>
