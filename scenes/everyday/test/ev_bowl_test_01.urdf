<?xml version="1.0"?>
<robot name="ev_bowl_test_01">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0429"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_bowl_test_01.obj"/></geometry><material name="c"><color rgba="0.25 0.55 0.85 1"/></material></visual>
    <collision><origin xyz="0.000000 0.000000 -0.017667" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.03290" length="0.00600"/></geometry></collision>
    <collision><origin xyz="0.041506 0.000000 0.000116" rpy="0.000000 -0.350000 0.000000"/><geometry><box size="0.00600 0.02906 0.04157"/></geometry></collision>
    <collision><origin xyz="0.035945 0.020753 0.000116" rpy="0.000000 -0.350000 0.523599"/><geometry><box size="0.00600 0.02906 0.04157"/></geometry></collision>
    <collision><origin xyz="0.020753 0.035945 0.000116" rpy="0.000000 -0.350000 1.047198"/><geometry><box size="0.00600 0.02906 0.04157"/></geometry></collision>
    <collision><origin xyz="0.000000 0.041506 0.000116" rpy="-0.000000 -0.350000 1.570796"/><geometry><box size="0.00600 0.02906 0.04157"/></geometry></collision>
    <collision><origin xyz="-0.020753 0.035945 0.000116" rpy="0.000000 -0.350000 2.094395"/><geometry><box size="0.00600 0.02906 0.04157"/></geometry></collision>
    <collision><origin xyz="-0.035945 0.020753 0.000116" rpy="0.000000 -0.350000 2.617994"/><geometry><box size="0.00600 0.02906 0.04157"/></geometry></collision>
    <collision><origin xyz="-0.041506 0.000000 0.000116" rpy="0.000000 -0.350000 3.141593"/><geometry><box size="0.00600 0.02906 0.04157"/></geometry></collision>
    <collision><origin xyz="-0.035945 -0.020753 0.000116" rpy="0.000000 -0.350000 -2.617994"/><geometry><box size="0.00600 0.02906 0.04157"/></geometry></collision>
    <collision><origin xyz="-0.020753 -0.035945 0.000116" rpy="0.000000 -0.350000 -2.094395"/><geometry><box size="0.00600 0.02906 0.04157"/></geometry></collision>
    <collision><origin xyz="-0.000000 -0.041506 0.000116" rpy="0.000000 -0.350000 -1.570796"/><geometry><box size="0.00600 0.02906 0.04157"/></geometry></collision>
    <collision><origin xyz="0.020753 -0.035945 0.000116" rpy="0.000000 -0.350000 -1.047198"/><geometry><box size="0.00600 0.02906 0.04157"/></geometry></collision>
    <collision><origin xyz="0.035945 -0.020753 0.000116" rpy="0.000000 -0.350000 -0.523599"/><geometry><box size="0.00600 0.02906 0.04157"/></geometry></collision>
  </link>
</robot>
