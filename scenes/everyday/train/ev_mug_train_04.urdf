<?xml version="1.0"?>
<robot name="ev_mug_train_04">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0597"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_mug_train_04.obj"/></geometry><material name="c"><color rgba="0.9 0.7 0.2 1"/></material></visual>
    <collision><origin xyz="0.024831 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00500 0.02510 0.07840"/></geometry></collision>
    <collision><origin xyz="0.019806 0.018756 0.000000" rpy="0.000000 0.000000 0.523599"/><geometry><box size="0.00500 0.02510 0.07840"/></geometry></collision>
    <collision><origin xyz="0.006075 0.032486 0.000000" rpy="0.000000 0.000000 1.047198"/><geometry><box size="0.00500 0.02510 0.07840"/></geometry></collision>
    <collision><origin xyz="-0.012680 0.037512 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.00500 0.02510 0.07840"/></geometry></collision>
    <collision><origin xyz="-0.031436 0.032486 0.000000" rpy="0.000000 0.000000 2.094395"/><geometry><box size="0.00500 0.02510 0.07840"/></geometry></collision>
    <collision><origin xyz="-0.045167 0.018756 0.000000" rpy="0.000000 0.000000 2.617994"/><geometry><box size="0.00500 0.02510 0.07840"/></geometry></collision>
    <collision><origin xyz="-0.050192 0.000000 0.000000" rpy="0.000000 0.000000 3.141593"/><geometry><box size="0.00500 0.02510 0.07840"/></geometry></collision>
    <collision><origin xyz="-0.045167 -0.018756 0.000000" rpy="0.000000 0.000000 -2.617994"/><geometry><box size="0.00500 0.02510 0.07840"/></geometry></collision>
    <collision><origin xyz="-0.031436 -0.032486 0.000000" rpy="0.000000 0.000000 -2.094395"/><geometry><box size="0.00500 0.02510 0.07840"/></geometry></collision>
    <collision><origin xyz="-0.012680 -0.037512 0.000000" rpy="0.000000 0.000000 -1.570796"/><geometry><box size="0.00500 0.02510 0.07840"/></geometry></collision>
    <collision><origin xyz="0.006075 -0.032486 0.000000" rpy="0.000000 0.000000 -1.047198"/><geometry><box size="0.00500 0.02510 0.07840"/></geometry></collision>
    <collision><origin xyz="0.019806 -0.018756 0.000000" rpy="0.000000 0.000000 -0.523599"/><geometry><box size="0.00500 0.02510 0.07840"/></geometry></collision>
    <collision><origin xyz="-0.012680 0.000000 -0.036698" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.03751" length="0.00500"/></geometry></collision>
    <collision><origin xyz="0.049607 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00800 0.01200 0.04704"/></geometry></collision>
    <collision><origin xyz="0.037219 0.000000 0.023519" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.02478 0.01200 0.00800"/></geometry></collision>
    <collision><origin xyz="0.037219 0.000000 -0.023519" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.02478 0.01200 0.00800"/></geometry></collision>
  </link>
</robot>
