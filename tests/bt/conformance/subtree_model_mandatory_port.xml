<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: subtree model mandatory port; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <TreeNodesModel>
    <SubTree ID="Sub">
      <input_port name="in_name"/>
    </SubTree>
  </TreeNodesModel>
  <BehaviorTree ID="Sub">
    <AlwaysSuccess/>
  </BehaviorTree>
  <BehaviorTree ID="Main">
    <SubTree ID="Sub"/>
  </BehaviorTree>
</root>
