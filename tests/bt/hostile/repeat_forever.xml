<?xml version="1.0"?>
<!-- Hostile-input probe: an endless loop of an instant child (tree run never ended) -->
<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Repeat num_cycles="-1">
      <AlwaysSuccess/>
    </Repeat>
  </BehaviorTree>
</root>
