<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: script literals; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Script code="i := 42; h := 0x1F; r := 2.5; t := true; f := false; m := -1"/>
  </BehaviorTree>
</root>
