<?xml version="1.0"?>
<robot name="ev_bracket_train_05">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0507"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_bracket_train_05.obj"/></geometry><material name="c"><color rgba="0.25 0.55 0.85 1"/></material></visual>
    <collision><origin xyz="0.000000 -0.037590 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.09896 0.01701 0.04278"/></geometry></collision>
    <collision><origin xyz="-0.040972 0.008507 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01701 0.07518 0.04278"/></geometry></collision>
  </link>
</robot>
