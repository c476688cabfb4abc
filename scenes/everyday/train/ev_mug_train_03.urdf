<?xml version="1.0"?>
<robot name="ev_mug_train_03">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0548"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_mug_train_03.obj"/></geometry><material name="c"><color rgba="0.25 0.55 0.85 1"/></material></visual>
    <collision><origin xyz="0.021334 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00500 0.02178 0.08647"/></geometry></collision>
    <collision><origin xyz="0.017139 0.015658 0.000000" rpy="0.000000 0.000000 0.523599"/><geometry><box size="0.00500 0.02178 0.08647"/></geometry></collision>
    <collision><origin xyz="0.005676 0.027121 0.000000" rpy="0.000000 0.000000 1.047198"/><geometry><box size="0.00500 0.02178 0.08647"/></geometry></collision>
    <collision><origin xyz="-0.009982 0.031316 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.00500 0.02178 0.08647"/></geometry></collision>
    <collision><origin xyz="-0.025640 0.027121 0.000000" rpy="0.000000 0.000000 2.094395"/><geometry><box size="0.00500 0.02178 0.08647"/></geometry></collision>
    <collision><origin xyz="-0.037103 0.015658 0.000000" rpy="0.000000 0.000000 2.617994"/><geometry><box size="0.00500 0.02178 0.08647"/></geometry></collision>
    <collision><origin xyz="-0.041298 0.000000 0.000000" rpy="0.000000 0.000000 3.141593"/><geometry><box size="0.00500 0.02178 0.08647"/></geometry></collision>
    <collision><origin xyz="-0.037103 -0.015658 0.000000" rpy="0.000000 0.000000 -2.617994"/><geometry><box size="0.00500 0.02178 0.08647"/></geometry></collision>
    <collision><origin xyz="-0.025640 -0.027121 0.000000" rpy="0.000000 0.000000 -2.094395"/><geometry><box size="0.00500 0.02178 0.08647"/></geometry></collision>
    <collision><origin xyz="-0.009982 -0.031316 0.000000" rpy="0.000000 0.000000 -1.570796"/><geometry><box size="0.00500 0.02178 0.08647"/></geometry></collision>
    <collision><origin xyz="0.005676 -0.027121 0.000000" rpy="0.000000 0.000000 -1.047198"/><geometry><box size="0.00500 0.02178 0.08647"/></geometry></collision>
    <collision><origin xyz="0.017139 -0.015658 0.000000" rpy="0.000000 0.000000 -0.523599"/><geometry><box size="0.00500 0.02178 0.08647"/></geometry></collision>
    <collision><origin xyz="-0.009982 0.000000 -0.040736" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.03132" length="0.00500"/></geometry></collision>
    <collision><origin xyz="0.040713 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00800 0.01200 0.05188"/></geometry></collision>
    <collision><origin xyz="0.031024 0.000000 0.025942" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01938 0.01200 0.00800"/></geometry></collision>
    <collision><origin xyz="0.031024 0.000000 -0.025942" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01938 0.01200 0.00800"/></geometry></collision>
  </link>
</robot>
