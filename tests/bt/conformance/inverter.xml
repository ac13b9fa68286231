<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: inverter; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Inverter><AlwaysFailure/></Inverter>
  </BehaviorTree>
</root>
