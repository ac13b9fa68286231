<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: retry; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="n := 0"/>
      <RetryUntilSuccessful num_attempts="3"><ScriptCondition code="n += 1; n &gt;= 5"/></RetryUntilSuccessful>
    </Sequence>
  </BehaviorTree>
</root>
