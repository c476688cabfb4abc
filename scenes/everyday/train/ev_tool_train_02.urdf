<?xml version="1.0"?>
<robot name="ev_tool_train_02">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0618"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_tool_train_02.obj"/></geometry><material name="c"><color rgba="0.5 0.5 0.5 1"/></material></visual>
    <collision><origin xyz="0.000000 -0.014606 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.02645 0.13435 0.02116"/></geometry></collision>
    <collision><origin xyz="0.000000 0.064674 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.03421 0.06901 0.03358"/></geometry></collision>
  </link>
</robot>
