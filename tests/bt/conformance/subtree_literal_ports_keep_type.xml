<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: subtree literal ports keep type; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Math">
    <Script code="res := n + x; txt := s .. '-' .. n .. '-' .. lst"/>
  </BehaviorTree>
  <BehaviorTree ID="Main">
    <SubTree ID="Math" n="42" x="3.14" s="hello" lst="1;2;3" res="{res}" txt="{txt}"/>
  </BehaviorTree>
</root>
