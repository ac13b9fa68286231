<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: on halted; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="h := 0"/>
      <ReactiveSequence>
        <ScriptCondition code="h == 0" _post="k := 1"/>
        <Timeout msec="5"><Sleep msec="50" _onHalted="h := 1"/></Timeout>
      </ReactiveSequence>
    </Sequence>
  </BehaviorTree>
</root>
