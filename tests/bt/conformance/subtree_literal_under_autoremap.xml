<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: subtree literal under autoremap; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Print">
    <Script code="out := msg .. '!'"/>
  </BehaviorTree>
  <BehaviorTree ID="Main">
    <SubTree ID="Print" msg="foo" _autoremap="true"/>
  </BehaviorTree>
</root>
