<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: script logic; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Script code="la := true &amp;&amp; false; lo := true || false; n0 := !0; n2 := !2.5; lp := 1 || 0 &amp;&amp; 0"/>
  </BehaviorTree>
</root>
