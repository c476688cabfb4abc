<?xml version="1.0"?>
<robot name="ev_tool_test_01">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0421"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_tool_test_01.obj"/></geometry><material name="c"><color rgba="0.95 0.5 0.15 1"/></material></visual>
    <collision><origin xyz="0.000000 -0.016607 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.02075 0.17188 0.01660"/></geometry></collision>
    <collision><origin xyz="0.000000 0.083441 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.03821 0.05178 0.02321"/></geometry></collision>
  </link>
</robot>
