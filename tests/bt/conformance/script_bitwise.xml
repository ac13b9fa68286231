<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: script bitwise; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Script code="ba := 5 &amp; 3; bo := 5 | 3; bx := 5 ^ 3; bn := ~5; bp := 1 | 2 &amp; 3"/>
  </BehaviorTree>
</root>
