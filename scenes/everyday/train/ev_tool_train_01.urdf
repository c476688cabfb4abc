<?xml version="1.0"?>
<robot name="ev_tool_train_01">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0436"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_tool_train_01.obj"/></geometry><material name="c"><color rgba="0.2 0.7 0.7 1"/></material></visual>
    <collision><origin xyz="0.000000 -0.010962 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.02286 0.13481 0.01829"/></geometry></collision>
    <collision><origin xyz="0.000000 0.064905 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.02692 0.06151 0.03173"/></geometry></collision>
  </link>
</robot>
