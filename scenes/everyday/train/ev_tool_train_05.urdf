<?xml version="1.0"?>
<robot name="ev_tool_train_05">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0375"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_tool_train_05.obj"/></geometry><material name="c"><color rgba="0.9 0.7 0.2 1"/></material></visual>
    <collision><origin xyz="0.000000 -0.010978 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.02191 0.14543 0.01753"/></geometry></collision>
    <collision><origin xyz="0.000000 0.070214 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.02696 0.06777 0.02078"/></geometry></collision>
  </link>
</robot>
