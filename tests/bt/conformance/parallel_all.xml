<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: parallel all; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <ParallelAll max_failures="1">
      <AlwaysFailure/>
      <Script code="x := 2"/>
    </ParallelAll>
  </BehaviorTree>
</root>
