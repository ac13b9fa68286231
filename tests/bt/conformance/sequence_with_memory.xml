<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: sequence with memory; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="first := 0; n := 0"/>
      <RetryUntilSuccessful num_attempts="5">
        <SequenceWithMemory>
          <Script code="first += 1"/>
          <ScriptCondition code="n &gt;= 2" _post="n += 1"/>
        </SequenceWithMemory>
      </RetryUntilSuccessful>
    </Sequence>
  </BehaviorTree>
</root>
