<?xml version="1.0" encoding="UTF-8"?>
<!-- The whole mission: a top Sequence of the four class subtrees in the scenario's collection order
     (the paper's priority of collection). It
     includes collect_class.xml; the run fills the root blackboard from the scenario: n_<class>
     (parts of the class) and attempts_<class>. Edit the order here, no recompiling. -->
<root BTCPP_format="4" main_tree_to_execute="SortBattery">
  <include path="collect_class.xml"/>
  <BehaviorTree ID="SortBattery">
    <Sequence>
      <SubTree ID="CollectClass" name="collect_cover_plate_a" object_id="cover_plate_a"
               bin_id="bin_cover_plate_a" n_attempts="{attempts_cover_plate_a}" n_objects="{n_cover_plate_a}"/>
      <SubTree ID="CollectClass" name="collect_cover_plate_b" object_id="cover_plate_b"
               bin_id="bin_cover_plate_b" n_attempts="{attempts_cover_plate_b}" n_objects="{n_cover_plate_b}"/>
      <SubTree ID="CollectClass" name="collect_battery_module" object_id="battery_module"
               bin_id="bin_battery_module" n_attempts="{attempts_battery_module}" n_objects="{n_battery_module}"/>
      <SubTree ID="CollectClass" name="collect_l_bracket" object_id="l_bracket"
               bin_id="bin_l_bracket" n_attempts="{attempts_l_bracket}" n_objects="{n_l_bracket}"/>
    </Sequence>
  </BehaviorTree>
</root>
