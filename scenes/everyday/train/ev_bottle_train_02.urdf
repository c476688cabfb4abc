<?xml version="1.0"?>
<robot name="ev_bottle_train_02">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0478"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_bottle_train_02.obj"/></geometry><material name="c"><color rgba="0.9 0.7 0.2 1"/></material></visual>
    <collision><origin xyz="0.000000 0.000000 -0.015026" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.02074" length="0.08095"/></geometry></collision>
    <collision><origin xyz="0.000000 0.000000 0.040477" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.01078" length="0.03005"/></geometry></collision>
  </link>
</robot>
