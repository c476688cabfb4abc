<?xml version="1.0"?>
<robot name="ev_can_train_05">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.1001"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_can_train_05.obj"/></geometry><material name="c"><color rgba="0.95 0.5 0.15 1"/></material></visual>
    <collision><origin xyz="0.000000 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.03083" length="0.08436"/></geometry></collision>
  </link>
</robot>
