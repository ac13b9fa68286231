<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: precondition; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="x := 2"/>
      <Precondition if="x &gt; 1" else="FAILURE"><Script code="r := 'ran'"/></Precondition>
      <Precondition if="x &gt; 5" else="SUCCESS"><Script code="r := 'no'"/></Precondition>
    </Sequence>
  </BehaviorTree>
</root>
