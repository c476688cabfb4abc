<?xml version="1.0"?>
<robot name="ev_mug_train_06">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0531"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_mug_train_06.obj"/></geometry><material name="c"><color rgba="0.6 0.35 0.75 1"/></material></visual>
    <collision><origin xyz="0.022071 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00500 0.02220 0.08133"/></geometry></collision>
    <collision><origin xyz="0.017772 0.016045 0.000000" rpy="0.000000 0.000000 0.523599"/><geometry><box size="0.00500 0.02220 0.08133"/></geometry></collision>
    <collision><origin xyz="0.006026 0.027791 0.000000" rpy="0.000000 0.000000 1.047198"/><geometry><box size="0.00500 0.02220 0.08133"/></geometry></collision>
    <collision><origin xyz="-0.010019 0.032090 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.00500 0.02220 0.08133"/></geometry></collision>
    <collision><origin xyz="-0.026064 0.027791 0.000000" rpy="0.000000 0.000000 2.094395"/><geometry><box size="0.00500 0.02220 0.08133"/></geometry></collision>
    <collision><origin xyz="-0.037810 0.016045 0.000000" rpy="0.000000 0.000000 2.617994"/><geometry><box size="0.00500 0.02220 0.08133"/></geometry></collision>
    <collision><origin xyz="-0.042109 0.000000 0.000000" rpy="0.000000 0.000000 3.141593"/><geometry><box size="0.00500 0.02220 0.08133"/></geometry></collision>
    <collision><origin xyz="-0.037810 -0.016045 0.000000" rpy="0.000000 0.000000 -2.617994"/><geometry><box size="0.00500 0.02220 0.08133"/></geometry></collision>
    <collision><origin xyz="-0.026064 -0.027791 0.000000" rpy="0.000000 0.000000 -2.094395"/><geometry><box size="0.00500 0.02220 0.08133"/></geometry></collision>
    <collision><origin xyz="-0.010019 -0.032090 0.000000" rpy="0.000000 0.000000 -1.570796"/><geometry><box size="0.00500 0.02220 0.08133"/></geometry></collision>
    <collision><origin xyz="0.006026 -0.027791 0.000000" rpy="0.000000 0.000000 -1.047198"/><geometry><box size="0.00500 0.02220 0.08133"/></geometry></collision>
    <collision><origin xyz="0.017772 -0.016045 0.000000" rpy="0.000000 0.000000 -0.523599"/><geometry><box size="0.00500 0.02220 0.08133"/></geometry></collision>
    <collision><origin xyz="-0.010019 0.000000 -0.038166" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.03209" length="0.00500"/></geometry></collision>
    <collision><origin xyz="0.041524 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00800 0.01200 0.04880"/></geometry></collision>
    <collision><origin xyz="0.031798 0.000000 0.024400" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01945 0.01200 0.00800"/></geometry></collision>
    <collision><origin xyz="0.031798 0.000000 -0.024400" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01945 0.01200 0.00800"/></geometry></collision>
  </link>
</robot>
