<?xml version="1.0"?>
<robot name="ev_mug_train_02">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0500"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_mug_train_02.obj"/></geometry><material name="c"><color rgba="0.85 0.3 0.25 1"/></material></visual>
    <collision><origin xyz="0.020948 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00500 0.02162 0.07839"/></geometry></collision>
    <collision><origin xyz="0.016794 0.015503 0.000000" rpy="0.000000 0.000000 0.523599"/><geometry><box size="0.00500 0.02162 0.07839"/></geometry></collision>
    <collision><origin xyz="0.005446 0.026852 0.000000" rpy="0.000000 0.000000 1.047198"/><geometry><box size="0.00500 0.02162 0.07839"/></geometry></collision>
    <collision><origin xyz="-0.010057 0.031006 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.00500 0.02162 0.07839"/></geometry></collision>
    <collision><origin xyz="-0.025560 0.026852 0.000000" rpy="0.000000 0.000000 2.094395"/><geometry><box size="0.00500 0.02162 0.07839"/></geometry></collision>
    <collision><origin xyz="-0.036909 0.015503 0.000000" rpy="0.000000 0.000000 2.617994"/><geometry><box size="0.00500 0.02162 0.07839"/></geometry></collision>
    <collision><origin xyz="-0.041063 0.000000 0.000000" rpy="0.000000 0.000000 3.141593"/><geometry><box size="0.00500 0.02162 0.07839"/></geometry></collision>
    <collision><origin xyz="-0.036909 -0.015503 0.000000" rpy="0.000000 0.000000 -2.617994"/><geometry><box size="0.00500 0.02162 0.07839"/></geometry></collision>
    <collision><origin xyz="-0.025560 -0.026852 0.000000" rpy="0.000000 0.000000 -2.094395"/><geometry><box size="0.00500 0.02162 0.07839"/></geometry></collision>
    <collision><origin xyz="-0.010057 -0.031006 0.000000" rpy="0.000000 0.000000 -1.570796"/><geometry><box size="0.00500 0.02162 0.07839"/></geometry></collision>
    <collision><origin xyz="0.005446 -0.026852 0.000000" rpy="0.000000 0.000000 -1.047198"/><geometry><box size="0.00500 0.02162 0.07839"/></geometry></collision>
    <collision><origin xyz="0.016794 -0.015503 0.000000" rpy="0.000000 0.000000 -0.523599"/><geometry><box size="0.00500 0.02162 0.07839"/></geometry></collision>
    <collision><origin xyz="-0.010057 0.000000 -0.036693" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.03101" length="0.00500"/></geometry></collision>
    <collision><origin xyz="0.040478 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00800 0.01200 0.04703"/></geometry></collision>
    <collision><origin xyz="0.030713 0.000000 0.023516" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01953 0.01200 0.00800"/></geometry></collision>
    <collision><origin xyz="0.030713 0.000000 -0.023516" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01953 0.01200 0.00800"/></geometry></collision>
  </link>
</robot>
