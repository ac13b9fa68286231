<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: script bool entry takes number; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Script code="t := true; t = 5; q := -1; q = 2.5"/>
  </BehaviorTree>
</root>
