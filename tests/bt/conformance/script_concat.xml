<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: script concat; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Script code="s1 := 'v' .. 1.5; s2 := 'v' .. true; s3 := 'n' .. 42; s4 := 'a' .. 'b'; s5 := 'x' + 'y'"/>
  </BehaviorTree>
</root>
