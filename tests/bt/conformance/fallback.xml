<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: fallback; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Fallback>
      <AlwaysFailure/>
      <Script code="log := 'B'"/>
      <Script code="log := 'C'"/>
    </Fallback>
  </BehaviorTree>
</root>
