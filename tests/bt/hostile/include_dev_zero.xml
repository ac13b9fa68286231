<?xml version="1.0"?>
<!-- Hostile-input probe: an include of /dev/zero (was an endless read) -->
<root BTCPP_format="4">
  <include path="/dev/zero"/>
  <BehaviorTree ID="Main">
    <AlwaysSuccess/>
  </BehaviorTree>
</root>
