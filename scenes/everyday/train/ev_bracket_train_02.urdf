<?xml version="1.0"?>
<robot name="ev_bracket_train_02">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0257"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_bracket_train_02.obj"/></geometry><material name="c"><color rgba="0.2 0.7 0.7 1"/></material></visual>
    <collision><origin xyz="0.000000 -0.036703 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.06563 0.01205 0.03828"/></geometry></collision>
    <collision><origin xyz="-0.026791 0.006026 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01205 0.07341 0.03828"/></geometry></collision>
  </link>
</robot>
