<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: force; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <ForceSuccess><AlwaysFailure/></ForceSuccess>
      <Script code="x := 1"/>
      <ForceFailure><AlwaysSuccess/></ForceFailure>
      <Script code="x := 2"/>
    </Sequence>
  </BehaviorTree>
</root>
