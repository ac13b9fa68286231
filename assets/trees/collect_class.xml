<?xml version="1.0" encoding="UTF-8"?>
<!-- The paper's Figure 2 subtree: collect n_objects parts of one class into its bin.
     Ports: object_id (part class), bin_id (the goal id of that class's bin), n_attempts (tries per
     part before it is given up), n_objects (parts of that class in the scene).
     Each cycle: a part of this class still held (its drive to the bin failed) is put away and
     is the cycle's part; one of another class is put away first. Then: go to the nearest view
     point where parts of the class may still be seen, look at the table, have the operator
     initialise the tracker on one part (moving on to the next view point while none is in view;
     n_view_points on the root blackboard), move to a base pose from which it is reachable if it
     is not, grasp, drive to the bin (three tries: a replan around an obstacle) and place. A failed try is retried from the view point (another suction point, a
     replan, a re-detection where a dropped part fell); after n_attempts the part is given up with
     its reason and the next cycle goes on: one part never stops the run. -->
<root BTCPP_format="4">
  <BehaviorTree ID="CollectClass">
    <Repeat num_cycles="{n_objects}">
      <Fallback>
        <RetryUntilSuccessful num_attempts="{n_attempts}">
          <Fallback>
            <!-- A part of this class still held (its drive to the bin failed): this cycle's part. -->
            <Sequence name="put_away_held_part_of_this_class">
              <IsHoldingPart for_bin="{bin_id}" bin_id="{held_bin}"/>
              <NavigateTo goal="{bin_id}"/>
              <Place bin_id="{bin_id}"/>
            </Sequence>
            <Sequence>
              <Fallback name="put_away_held_part_of_another_class">
                <Inverter>
                  <IsHoldingPart bin_id="{held_bin}"/>
                </Inverter>
                <Sequence>
                  <NavigateTo goal="{held_bin}"/>
                  <Place bin_id="{held_bin}"/>
                </Sequence>
              </Fallback>
              <RetryUntilSuccessful name="search_view_points" num_attempts="{@n_view_points}">
                <Sequence>
                  <ComputePose view_point="true" object_id="{object_id}" target_pose="{target_pose}" base_pose="{view_pose}"/>
                  <NavigateTo goal="{view_pose}"/>
                  <LookAtTable/>
                  <DetectObject object_id="{object_id}" target_pose="{target_pose}" part="{part}"/>
                </Sequence>
              </RetryUntilSuccessful>
              <Fallback>
                <IsObjectReachable target_pose="{target_pose}"/>
                <Sequence>
                  <ComputePose view_point="false" object_id="{object_id}" target_pose="{target_pose}" base_pose="{grasp_pose}"/>
                  <NavigateTo goal="{grasp_pose}"/>
                  <DetectObject object_id="{object_id}" target_pose="{target_pose}" part="{part}" refine="true"/>
                  <IsObjectReachable target_pose="{target_pose}"/>
                </Sequence>
              </Fallback>
              <Grasp object_id="{object_id}" target_pose="{target_pose}"/>
              <RetryUntilSuccessful name="drive_to_bin" num_attempts="3">
                <NavigateTo goal="{bin_id}"/>
              </RetryUntilSuccessful>
              <Place bin_id="{bin_id}"/>
            </Sequence>
          </Fallback>
        </RetryUntilSuccessful>
        <GiveUpPart part="{part}" object_id="{object_id}"/>
      </Fallback>
    </Repeat>
  </BehaviorTree>
</root>
