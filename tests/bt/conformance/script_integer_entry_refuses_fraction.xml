<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: script integer entry refuses fraction; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Script code="a := 1; a = 2.5"/>
  </BehaviorTree>
</root>
