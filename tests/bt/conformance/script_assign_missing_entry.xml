<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: script assign missing entry; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Script code="y = 1"/>
  </BehaviorTree>
</root>
