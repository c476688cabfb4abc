<?xml version="1.0"?>
<robot name="ev_bowl_test_00">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0429"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_bowl_test_00.obj"/></geometry><material name="c"><color rgba="0.85 0.3 0.25 1"/></material></visual>
    <collision><origin xyz="0.000000 0.000000 -0.018359" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.03202" length="0.00600"/></geometry></collision>
    <collision><origin xyz="0.040392 0.000000 0.000137" rpy="0.000000 -0.350000 0.000000"/><geometry><box size="0.00600 0.02844 0.04299"/></geometry></collision>
    <collision><origin xyz="0.034980 0.020196 0.000137" rpy="0.000000 -0.350000 0.523599"/><geometry><box size="0.00600 0.02844 0.04299"/></geometry></collision>
    <collision><origin xyz="0.020196 0.034980 0.000137" rpy="0.000000 -0.350000 1.047198"/><geometry><box size="0.00600 0.02844 0.04299"/></geometry></collision>
    <collision><origin xyz="0.000000 0.040392 0.000137" rpy="-0.000000 -0.350000 1.570796"/><geometry><box size="0.00600 0.02844 0.04299"/></geometry></collision>
    <collision><origin xyz="-0.020196 0.034980 0.000137" rpy="0.000000 -0.350000 2.094395"/><geometry><box size="0.00600 0.02844 0.04299"/></geometry></collision>
    <collision><origin xyz="-0.034980 0.020196 0.000137" rpy="0.000000 -0.350000 2.617994"/><geometry><box size="0.00600 0.02844 0.04299"/></geometry></collision>
    <collision><origin xyz="-0.040392 0.000000 0.000137" rpy="0.000000 -0.350000 3.141593"/><geometry><box size="0.00600 0.02844 0.04299"/></geometry></collision>
    <collision><origin xyz="-0.034980 -0.020196 0.000137" rpy="0.000000 -0.350000 -2.617994"/><geometry><box size="0.00600 0.02844 0.04299"/></geometry></collision>
    <collision><origin xyz="-0.020196 -0.034980 0.000137" rpy="0.000000 -0.350000 -2.094395"/><geometry><box size="0.00600 0.02844 0.04299"/></geometry></collision>
    <collision><origin xyz="-0.000000 -0.040392 0.000137" rpy="0.000000 -0.350000 -1.570796"/><geometry><box size="0.00600 0.02844 0.04299"/></geometry></collision>
    <collision><origin xyz="0.020196 -0.034980 0.000137" rpy="0.000000 -0.350000 -1.047198"/><geometry><box size="0.00600 0.02844 0.04299"/></geometry></collision>
    <collision><origin xyz="0.034980 -0.020196 0.000137" rpy="0.000000 -0.350000 -0.523599"/><geometry><box size="0.00600 0.02844 0.04299"/></geometry></collision>
  </link>
</robot>
