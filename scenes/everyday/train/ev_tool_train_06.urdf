<?xml version="1.0"?>
<robot name="ev_tool_train_06">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0442"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_tool_train_06.obj"/></geometry><material name="c"><color rgba="0.3 0.75 0.35 1"/></material></visual>
    <collision><origin xyz="0.000000 -0.012775 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.02059 0.12359 0.01647"/></geometry></collision>
    <collision><origin xyz="0.000000 0.059293 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.03055 0.06690 0.03360"/></geometry></collision>
  </link>
</robot>
