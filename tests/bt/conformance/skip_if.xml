<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: skip if; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="x := 1"/>
      <Script code="r := 'ran'" _skipIf="x == 1"/>
      <Script code="s := 'ran'" _skipIf="x == 2"/>
    </Sequence>
  </BehaviorTree>
</root>
