<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: post conditions; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="a := 0; b := 0; c := 0"/>
      <AlwaysSuccess _onSuccess="a := 1" _post="c += 1"/>
      <ForceSuccess><AlwaysFailure _onFailure="b := 2" _post="c += 1"/></ForceSuccess>
    </Sequence>
  </BehaviorTree>
</root>
