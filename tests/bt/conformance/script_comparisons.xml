<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: script comparisons; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Script code="lt := 1 &lt; 2; le := 2 &lt;= 2; gt := 1 &gt; 2; ge := 3 &gt;= 4; eq := 0.1 + 0.2 == 0.3; ne := 'a' != 'b'; ch := 1 &lt; 2 &lt; 3; sn := '10' &gt; 9"/>
  </BehaviorTree>
</root>
