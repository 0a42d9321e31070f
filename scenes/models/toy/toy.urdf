<?xml version="1.0"?>
<robot name="toy">
  <link name="body">
    <inertial>
      <origin xyz="0.004 -0.002 0.012" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="2.0e-5" ixy="0" ixz="0" iyy="3.0e-5" iyz="0" izz="3.5e-5"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><mesh filename="package://toy/meshes/body.obj" scale="0.06 0.04 0.03"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><mesh filename="package://toy/meshes/body.obj" scale="0.06 0.04 0.03"/></geometry>
    </visual>
  </link>
  <link name="foot">
    <collision>
      <geometry><box size="0.05 0.035 0.004"/></geometry>
    </collision>
  </link>
  <joint name="body_foot" type="fixed">
    <parent link="body"/>
    <child link="foot"/>
    <origin xyz="0 0 -0.002" rpy="0 0 0"/>
  </joint>
</robot>
