<?xml version="1.0"?>
<!-- A tray with slanted walls (issue 22): a 30 x 20 cm floor 1 cm thick on
     the ground and four walls 7 cm high, 8 mm thick, leaning outwards by
     20 degrees from the floor's edges; the links are joined by fixed joints.
     Boxes placed by hand for tests/test_containers.py. -->
<robot name="tray_slanted">
  <link name="floor">
    <collision>
      <origin xyz="0 0 0.005"/>
      <geometry><box size="0.3 0.2 0.01"/></geometry>
    </collision>
  </link>
  <link name="wall_yp">
    <collision>
      <origin xyz="0.000000 0.115729 0.041521" rpy="-0.349066 0.000000 0.000000"/>
      <geometry><box size="0.363883 0.008000 0.070000"/></geometry>
    </collision>
  </link>
  <joint name="wall_yp_joint" type="fixed"><parent link="floor"/><child link="wall_yp"/></joint>
  <link name="wall_xp">
    <collision>
      <origin xyz="0.165729 0.000000 0.041521" rpy="0.000000 0.349066 0.000000"/>
      <geometry><box size="0.008000 0.263883 0.070000"/></geometry>
    </collision>
  </link>
  <joint name="wall_xp_joint" type="fixed"><parent link="floor"/><child link="wall_xp"/></joint>
  <link name="wall_ym">
    <collision>
      <origin xyz="0.000000 -0.115729 0.041521" rpy="0.349066 0.000000 0.000000"/>
      <geometry><box size="0.363883 0.008000 0.070000"/></geometry>
    </collision>
  </link>
  <joint name="wall_ym_joint" type="fixed"><parent link="floor"/><child link="wall_ym"/></joint>
  <link name="wall_xm">
    <collision>
      <origin xyz="-0.165729 0.000000 0.041521" rpy="0.000000 -0.349066 0.000000"/>
      <geometry><box size="0.008000 0.263883 0.070000"/></geometry>
    </collision>
  </link>
  <joint name="wall_xm_joint" type="fixed"><parent link="floor"/><child link="wall_xm"/></joint>
</robot>
