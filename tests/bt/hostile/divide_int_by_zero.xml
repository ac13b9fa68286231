<?xml version="1.0"?>
<!-- Hostile-input probe: an integer entry divided by zero (stored -9223372036854775808) -->
<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Script code="a := 1; a := a / 0.0"/>
  </BehaviorTree>
</root>
