<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: parallel defaults; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Parallel>
      <Script code="x := 1"/>
      <AlwaysFailure/>
    </Parallel>
  </BehaviorTree>
</root>
