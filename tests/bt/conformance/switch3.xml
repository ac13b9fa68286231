<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: switch3; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="v := 'b'"/>
      <Switch3 variable="{v}" case_1="a" case_2="b" case_3="c">
        <Script code="r := 1"/>
        <Script code="r := 2"/>
        <Script code="r := 3"/>
        <Script code="r := 0"/>
      </Switch3>
    </Sequence>
  </BehaviorTree>
</root>
