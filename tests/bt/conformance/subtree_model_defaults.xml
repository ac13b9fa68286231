<?xml version="1.0"?>
<!-- BehaviorTree.CPP 4.10 conformance: subtree model defaults; its status and blackboard are in expectations.json -->
<root BTCPP_format="4" main_tree_to_execute="Main">
  <TreeNodesModel>
    <SubTree ID="Sub">
      <input_port name="in_value" default="42"/>
      <input_port name="in_name"/>
      <output_port name="out_result" default="{output}"/>
      <output_port name="out_state"/>
    </SubTree>
  </TreeNodesModel>
  <BehaviorTree ID="Sub">
    <Sequence>
      <ScriptCondition code="in_name == 'john' &amp;&amp; in_value == 42"/>
      <Script code="out_result := in_value + 27; out_state := 'ACTIVE'"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="name := 'john'"/>
      <SubTree ID="Sub" in_name="{name}" out_state="{state}"/>
      <ScriptCondition code="output == 69 &amp;&amp; state == 'ACTIVE'"/>
    </Sequence>
  </BehaviorTree>
</root>
