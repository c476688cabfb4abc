<?xml version="1.0"?>
<robot name="ev_tool_test_00">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0575"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_tool_test_00.obj"/></geometry><material name="c"><color rgba="0.6 0.35 0.75 1"/></material></visual>
    <collision><origin xyz="0.000000 -0.017249 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.02495 0.13146 0.01996"/></geometry></collision>
    <collision><origin xyz="0.000000 0.063231 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.03950 0.06926 0.02859"/></geometry></collision>
  </link>
</robot>
