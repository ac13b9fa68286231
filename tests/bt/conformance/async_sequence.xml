<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: async sequence; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <AsyncSequence>
      <Script code="log := 'A'"/>
      <Script code="log = log .. 'B'"/>
    </AsyncSequence>
  </BehaviorTree>
</root>
