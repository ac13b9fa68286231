<?xml version="1.0"?>
<!-- KUKA KMR iiwa: KMP 200 omniMove base, LBR iiwa 14 R820 arm, OnRobot VG10 suction gripper,
     eye-in-hand RGB-D camera and two SICK S300 laser frames. Joint origins and limits follow the
     public iiwa14 URDFs; the other figures are the makers' nominal ones.
     The base link origin is the centre of the base footprint on the floor; the planar (x, y, yaw)
     mobility of the base is added by the simulator. Limits the URDF cannot express (accelerations,
     base speed limits, sensor parameters) are in kmr_iiwa.json. -->
<robot name="kmr_iiwa">
  <material name="kuka_orange"><color rgba="0.96 0.47 0.0 1"/></material>
  <material name="kuka_grey"><color rgba="0.55 0.55 0.58 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1"/></material>
  <material name="gripper_blue"><color rgba="0.2 0.35 0.75 1"/></material>
  <material name="sick_yellow"><color rgba="0.95 0.8 0.1 1"/></material>
  <link name="base_link">
    <inertial><origin xyz="0 0 0.35"/><mass value="390"/><inertia ixx="28.82425" ixy="0" ixz="0" iyy="53.833" iyz="0" izz="50.80725"/></inertial>
    <visual><origin xyz="0 0 0.35"/><geometry><box size="1.08 0.63 0.7"/></geometry><material name="kuka_grey"/></visual>
    <collision><origin xyz="0 0 0.35"/><geometry><box size="1.08 0.63 0.7"/></geometry></collision>
  </link>
  <!-- The five frame links (lasers, flange, cup lip, lens) have a visual for URDF viewers but no
       collision: their parts lie inside (or within 2 mm of) a neighbour's collision geometry, and a
       collision here would add contact colliders in the simulator and FCL objects and self pairs
       in the arm planner (tests/tools/check_urdf_test.sh lists why for each). Their visuals stay
       hidden from the eye-in-hand camera (behind its optical centre or outside its view) and the
       laser bodies inside base_link's box, so the rendered images do not change. -->
  <!-- SICK S300 scanner body (about 0.10 m wide, 0.15 m high) around the scan plane's origin. -->
  <link name="laser_front">
    <visual><origin xyz="0 0 0"/><geometry><cylinder radius="0.05" length="0.15"/></geometry><material name="sick_yellow"/></visual>
  </link>
  <joint name="laser_front_joint" type="fixed"><parent link="base_link"/><child link="laser_front"/><origin xyz="0.464 -0.256 0.117" rpy="0 0 -0.7853981633974483"/></joint>
  <link name="laser_rear">
    <visual><origin xyz="0 0 0"/><geometry><cylinder radius="0.05" length="0.15"/></geometry><material name="sick_yellow"/></visual>
  </link>
  <joint name="laser_rear_joint" type="fixed"><parent link="base_link"/><child link="laser_rear"/><origin xyz="-0.464 0.256 0.117" rpy="0 0 2.356194490192345"/></joint>
  <link name="iiwa_link_0">
    <inertial><origin xyz="-0.1 0 0.07"/><mass value="5"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/></inertial>
    <visual><origin xyz="0 0 0.07875"/><geometry><cylinder radius="0.11" length="0.1575"/></geometry><material name="kuka_grey"/></visual>
    <collision><origin xyz="0 0 0.07875"/><geometry><cylinder radius="0.11" length="0.1575"/></geometry></collision>
  </link>
  <joint name="iiwa_mount_joint" type="fixed"><parent link="base_link"/><child link="iiwa_link_0"/><origin xyz="0.363 -0.184 0.7" rpy="0 0 -1.5707963267948966"/></joint>
  <link name="iiwa_link_1">
    <inertial><origin xyz="0 -0.03 0.12"/><mass value="5.76"/><inertia ixx="0.0333" ixy="0" ixz="0" iyy="0.033" iyz="0" izz="0.0123"/></inertial>
    <visual><origin xyz="0 0 0.10125" rpy="0 0 0"/><geometry><cylinder radius="0.09" length="0.2025"/></geometry><material name="kuka_orange"/></visual>
    <collision><origin xyz="0 0 0.10125" rpy="0 0 0"/><geometry><cylinder radius="0.09" length="0.2025"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_1" type="revolute"><parent link="iiwa_link_0"/><child link="iiwa_link_1"/><origin xyz="0 0 0.1575" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.96706" upper="2.96706" velocity="1.48353" effort="320"/></joint>
  <link name="iiwa_link_2">
    <inertial><origin xyz="0.0003 0.059 0.042"/><mass value="6.35"/><inertia ixx="0.0305" ixy="0" ixz="0" iyy="0.0304" iyz="0" izz="0.011"/></inertial>
    <visual><origin xyz="0 0.10225 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.08" length="0.2045"/></geometry><material name="kuka_grey"/></visual>
    <collision><origin xyz="0 0.10225 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.08" length="0.2045"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_2" type="revolute"><parent link="iiwa_link_1"/><child link="iiwa_link_2"/><origin xyz="0 0 0.2025" rpy="1.5707963267948966 0 3.141592653589793"/><axis xyz="0 0 1"/><limit lower="-2.094395" upper="2.094395" velocity="1.48353" effort="320"/></joint>
  <link name="iiwa_link_3">
    <inertial><origin xyz="0 0.03 0.13"/><mass value="3.5"/><inertia ixx="0.025" ixy="0" ixz="0" iyy="0.0238" iyz="0" izz="0.0076"/></inertial>
    <visual><origin xyz="0 0 0.07275" rpy="0 0 0"/><geometry><cylinder radius="0.08" length="0.1455"/></geometry><material name="kuka_orange"/></visual>
    <collision><origin xyz="0 0 0.07275" rpy="0 0 0"/><geometry><cylinder radius="0.08" length="0.1455"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_3" type="revolute"><parent link="iiwa_link_2"/><child link="iiwa_link_3"/><origin xyz="0 0.2045 0" rpy="1.5707963267948966 0 3.141592653589793"/><axis xyz="0 0 1"/><limit lower="-2.96706" upper="2.96706" velocity="1.745329" effort="176"/></joint>
  <link name="iiwa_link_4">
    <inertial><origin xyz="0 0.067 0.034"/><mass value="3.5"/><inertia ixx="0.017" ixy="0" ixz="0" iyy="0.0164" iyz="0" izz="0.006"/></inertial>
    <visual><origin xyz="0 0.09225 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.075" length="0.1845"/></geometry><material name="kuka_grey"/></visual>
    <collision><origin xyz="0 0.09225 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.075" length="0.1845"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_4" type="revolute"><parent link="iiwa_link_3"/><child link="iiwa_link_4"/><origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.094395" upper="2.094395" velocity="1.308997" effort="176"/></joint>
  <link name="iiwa_link_5">
    <inertial><origin xyz="0.0001 0.021 0.076"/><mass value="3.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.0087" iyz="0" izz="0.00449"/></inertial>
    <visual><origin xyz="0 0 0.07275" rpy="0 0 0"/><geometry><cylinder radius="0.07" length="0.1455"/></geometry><material name="kuka_orange"/></visual>
    <collision><origin xyz="0 0 0.07275" rpy="0 0 0"/><geometry><cylinder radius="0.07" length="0.1455"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_5" type="revolute"><parent link="iiwa_link_4"/><child link="iiwa_link_5"/><origin xyz="0 0.1845 0" rpy="-1.5707963267948966 3.141592653589793 0"/><axis xyz="0 0 1"/><limit lower="-2.96706" upper="2.96706" velocity="2.268928" effort="110"/></joint>
  <link name="iiwa_link_6">
    <inertial><origin xyz="0 0.0006 0.0004"/><mass value="1.8"/><inertia ixx="0.0049" ixy="0" ixz="0" iyy="0.0047" iyz="0" izz="0.0036"/></inertial>
    <visual><origin xyz="0 0.0405 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.065" length="0.081"/></geometry><material name="kuka_grey"/></visual>
    <collision><origin xyz="0 0.0405 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.065" length="0.081"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_6" type="revolute"><parent link="iiwa_link_5"/><child link="iiwa_link_6"/><origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.094395" upper="2.094395" velocity="2.356194490192345" effort="40"/></joint>
  <link name="iiwa_link_7">
    <inertial><origin xyz="0 0 0.02"/><mass value="1.2"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <visual><origin xyz="0 0 0.0225" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.045"/></geometry><material name="kuka_grey"/></visual>
    <collision><origin xyz="0 0 0.0225" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.045"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_7" type="revolute"><parent link="iiwa_link_6"/><child link="iiwa_link_7"/><origin xyz="0 0.081 0" rpy="-1.5707963267948966 3.141592653589793 0"/><axis xyz="0 0 1"/><limit lower="-3.054326" upper="3.054326" velocity="2.356194490192345" effort="40"/></joint>
  <!-- The ISO 9409-1-50 mounting face (63 mm), the last 4 mm of iiwa_link_7. -->
  <link name="iiwa_flange">
    <visual><origin xyz="0 0 -0.002"/><geometry><cylinder radius="0.0315" length="0.004"/></geometry><material name="kuka_grey"/></visual>
  </link>
  <joint name="iiwa_flange_joint" type="fixed"><parent link="iiwa_link_7"/><child link="iiwa_flange"/><origin xyz="0 0 0.045" rpy="0 0 0"/></joint>
  <link name="vg10_gripper">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.7"/><inertia ixx="0.0010" ixy="0" ixz="0" iyy="0.0010" iyz="0" izz="0.0013"/></inertial>
    <visual><origin xyz="0 0 0.015"/><geometry><box size="0.10 0.10 0.03"/></geometry><material name="gripper_blue"/></visual>
    <collision><origin xyz="0 0 0.015"/><geometry><box size="0.10 0.10 0.03"/></geometry></collision>
  </link>
  <joint name="vg10_joint" type="fixed"><parent link="iiwa_flange"/><child link="vg10_gripper"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <!-- The cup and its stem: the only link allowed to touch the part being grasped. -->
  <link name="vg10_cup">
    <inertial><origin xyz="0 0 0.06"/><mass value="0.1"/><inertia ixx="0.00004" ixy="0" ixz="0" iyy="0.00004" iyz="0" izz="0.00002"/></inertial>
    <visual><origin xyz="0 0 0.06"/><geometry><cylinder radius="0.02" length="0.06"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0.06"/><geometry><cylinder radius="0.02" length="0.06"/></geometry></collision>
  </link>
  <joint name="vg10_cup_joint" type="fixed"><parent link="vg10_gripper"/><child link="vg10_cup"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <!-- The tool point is the cup's lip: a 5 mm rim of the 40 mm cup, ending at the tool point. -->
  <link name="suction_cup">
    <visual><origin xyz="0 0 -0.0025"/><geometry><cylinder radius="0.021" length="0.005"/></geometry><material name="dark"/></visual>
  </link>
  <joint name="suction_cup_joint" type="fixed"><parent link="vg10_cup"/><child link="suction_cup"/><origin xyz="0 0 0.09" rpy="0 0 0"/></joint>
  <link name="camera_link">
    <inertial><origin xyz="0 0 0"/><mass value="0.1"/><inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><box size="0.09 0.025 0.025"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.09 0.025 0.025"/></geometry></collision>
  </link>
  <joint name="camera_joint" type="fixed"><parent link="iiwa_flange"/><child link="camera_link"/><origin xyz="0 0.075 0.03" rpy="0 0 0"/></joint>
  <!-- The colour lens, 2 mm proud of the camera body and ending 0.5 mm behind the optical centre
       (the camera's rays start there and go forward, so they never meet it). -->
  <link name="camera_optical_frame">
    <visual><origin xyz="0 0 -0.0015"/><geometry><cylinder radius="0.006" length="0.002"/></geometry><material name="dark"/></visual>
  </link>
  <joint name="camera_optical_joint" type="fixed"><parent link="camera_link"/><child link="camera_optical_frame"/><origin xyz="0 0 0.015" rpy="0 0 0"/></joint>
</robot>
