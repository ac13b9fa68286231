<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: while; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="x := 0"/>
      <Script code="r := 'ran'" _while="x == 1"/>
      <Script code="s := 'ran'" _while="x == 0"/>
    </Sequence>
  </BehaviorTree>
</root>
