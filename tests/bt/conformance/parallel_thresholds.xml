<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: parallel thresholds; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Parallel success_count="2" failure_count="2">
      <AlwaysSuccess/>
      <AlwaysFailure/>
      <Script code="x := 1"/>
    </Parallel>
  </BehaviorTree>
</root>
