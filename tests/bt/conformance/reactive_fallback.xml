<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: reactive fallback; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="done := false; ticks := 0"/>
      <ReactiveFallback>
        <ScriptCondition code="ticks += 1; done"/>
        <Sequence>
          <Sleep msec="10"/>
          <Script code="done = true"/>
        </Sequence>
      </ReactiveFallback>
    </Sequence>
  </BehaviorTree>
</root>
