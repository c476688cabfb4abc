<?xml version="1.0"?>
<robot name="block_disc">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.022"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><cylinder radius="0.022" length="0.025"/></geometry><material name="c"><color rgba="0.6 0.35 0.75 1"/></material></visual>
    <collision><geometry><cylinder radius="0.022" length="0.025"/></geometry></collision>
  </link>
</robot>
