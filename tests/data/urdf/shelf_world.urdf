<?xml version="1.0"?>
<!-- A shelf board fixed to the world (issue 22): a "world" link without
     geometry and a 60 x 30 x 2 cm board on a fixed joint 0.5 m up. -->
<robot name="shelf_world">
  <link name="world"/>
  <link name="board">
    <collision>
      <geometry><box size="0.6 0.3 0.02"/></geometry>
    </collision>
  </link>
  <joint name="world_to_board" type="fixed">
    <parent link="world"/>
    <child link="board"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
  </joint>
</robot>
