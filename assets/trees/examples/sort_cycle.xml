<?xml version="1.0"?>
<!-- The shape of one sorting cycle, with built-in nodes standing in for the robot's skills: a
     reactive guard, a SubTree with remapping, retries and pre/post conditions. -->
<root BTCPP_format="4" main_tree_to_execute="SortAll">
  <BehaviorTree ID="SortAll">
    <Sequence>
      <Script code="parts_left := 3; placed := 0; failures := 0"/>
      <ForceSuccess><KeepRunningUntilFailure>
        <Sequence>
          <ScriptCondition code="parts_left &gt; 0"/>
          <Fallback>
            <SubTree ID="SortOne" part="{parts_left}" placed="{placed}"/>
            <ForceFailure><Script code="failures += 1"/></ForceFailure>
          </Fallback>
        </Sequence>
      </KeepRunningUntilFailure></ForceSuccess>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="SortOne">
    <ReactiveSequence>
      <ScriptCondition code="part &gt;= 1"/>
      <Sequence>
        <RetryUntilSuccessful num_attempts="3">
          <Delay delay_msec="500"><AlwaysSuccess name="Detect"/></Delay>
        </RetryUntilSuccessful>
        <Timeout msec="2000">
          <Sleep name="GraspAndPlace" msec="1500"/>
        </Timeout>
        <Script code="part -= 1" _onSuccess="placed += 1"/>
      </Sequence>
    </ReactiveSequence>
  </BehaviorTree>
</root>
