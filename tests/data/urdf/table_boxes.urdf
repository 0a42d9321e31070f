<?xml version="1.0"?>
<!-- A table whose top is three boards side by side (issue 22): each
     30 x 60 x 3 cm, their tops at 0.75 m, together 90 x 60 cm; four legs. -->
<robot name="table_boxes">
  <link name="top">
    <collision><origin xyz="-0.3 0 0.735"/><geometry><box size="0.3 0.6 0.03"/></geometry></collision>
    <collision><origin xyz="0 0 0.735"/><geometry><box size="0.3 0.6 0.03"/></geometry></collision>
    <collision><origin xyz="0.3 0 0.735"/><geometry><box size="0.3 0.6 0.03"/></geometry></collision>
    <collision><origin xyz="0.4 0.25 0.36"/><geometry><box size="0.04 0.04 0.72"/></geometry></collision>
    <collision><origin xyz="-0.4 0.25 0.36"/><geometry><box size="0.04 0.04 0.72"/></geometry></collision>
    <collision><origin xyz="0.4 -0.25 0.36"/><geometry><box size="0.04 0.04 0.72"/></geometry></collision>
    <collision><origin xyz="-0.4 -0.25 0.36"/><geometry><box size="0.04 0.04 0.72"/></geometry></collision>
  </link>
</robot>
