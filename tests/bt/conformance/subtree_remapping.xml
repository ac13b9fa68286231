<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: subtree remapping; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Auto">
    <Script code="c := a + 1; _p := 5"/>
  </BehaviorTree>
  <BehaviorTree ID="Explicit">
    <Script code="out := x * 10"/>
  </BehaviorTree>
  <BehaviorTree ID="Same">
    <Script code="same := a + 2"/>
  </BehaviorTree>
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="a := 1"/>
      <SubTree ID="Auto" _autoremap="true"/>
      <SubTree ID="Explicit" x="{a}" out="{b}"/>
      <SubTree ID="Same" a="{=}" same="{=}"/>
    </Sequence>
  </BehaviorTree>
</root>
