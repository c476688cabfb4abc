<?xml version="1.0"?>
<robot name="ev_can_train_03">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0644"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_can_train_03.obj"/></geometry><material name="c"><color rgba="0.3 0.75 0.35 1"/></material></visual>
    <collision><origin xyz="0.000000 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.02654" length="0.07321"/></geometry></collision>
  </link>
</robot>
