<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: script arithmetic; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Script code="a := 1 + 2 * 3; b := (1 + 2) * 3; c := 7 / 2; d := 10 - 4 - 3; e := -2 * 3"/>
  </BehaviorTree>
</root>
