<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: script ternary; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Script code="t1 := 2 &gt; 1 ? 'yes' : 'no'; t2 := 0 ? 1 : 2; t3 := 1 ? 2 : 0 ? 3 : 4"/>
  </BehaviorTree>
</root>
