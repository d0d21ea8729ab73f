<?xml version="1.0"?>
<robot name="arm2">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="upper"><collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.04" length="0.4"/></geometry></collision></link>
  <link name="probe_tip"><collision><geometry><sphere radius="0.02"/></geometry></collision></link>
  <joint name="joint_1" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="1" effort="10"/></joint>
  <joint name="joint_2" type="continuous"><parent link="upper"/><child link="probe_tip"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/><limit velocity="1" effort="10"/></joint>
</robot>
