<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: script assignment operators; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Script code="a := 10; a += 5; a -= 3; a *= 2; a /= 4; d := 1.5; d += 1; s := 'ab'; s += 'cd'"/>
  </BehaviorTree>
</root>
