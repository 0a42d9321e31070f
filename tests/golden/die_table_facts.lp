% Golden instance: a 40 mm die released at rest 80 mm above the centre of
% a 1000 x 600 mm table (top 750 mm); it lands upright.  Three sampled
% instances: 1 lands upright on the table (desired), 2 falls off onto the
% floor (undesired: P1), 3 lands on the table on its left face
% (undesired: P3).
object1(die). object2(table,support). action(release).
has_face(die,top). has_face(die,bottom). has_face(die,front).
has_face(die,back). has_face(die,left). has_face(die,right).
top_height(table,750). surface_extent(table,-500,500,-300,300).
ground_height(0). half_size(die,20,20,20).

state(init).
position(init,die,0,0,850). euler(init,die,0,0,0).
lowest(init,die,830). highest(init,die,870).
tilt(init,die,0). tilt_heading(init,die,0).
face_angle(init,die,top,0). face_angle(init,die,bottom,3142).
face_angle(init,die,front,1571). face_angle(init,die,back,1571).
face_angle(init,die,left,1571). face_angle(init,die,right,1571).
lin_vel(init,die,0,0,0). speed(init,die,0).
ang_vel(init,die,0,0,0). ang_speed(init,die,0).
xy_area(init,die,1600). xy_area(init,table,600000).
xy_overlap(init,die,table,1600). xy_gap(init,die,table,0).
xy_boundary_gap(init,die,table,280).

state(goal).
position(goal,die,3,-2,770). euler(goal,die,1,-2,15).
lowest(goal,die,750). highest(goal,die,790).
tilt(goal,die,2). tilt_heading(goal,die,-1571).
face_angle(goal,die,top,2). face_angle(goal,die,bottom,3140).
face_angle(goal,die,front,1571). face_angle(goal,die,back,1571).
face_angle(goal,die,left,1570). face_angle(goal,die,right,1572).
lin_vel(goal,die,0,0,-1). speed(goal,die,1).
ang_vel(goal,die,3,-1,0). ang_speed(goal,die,3).
xy_area(goal,die,1600). xy_area(goal,table,600000).
xy_overlap(goal,die,table,1600). xy_gap(goal,die,table,0).
xy_boundary_gap(goal,die,table,278).

instance(1). instance(2). instance(3).

state(final(1)).
position(final(1),die,400,150,770). euler(final(1),die,0,0,-300).
lowest(final(1),die,750). highest(final(1),die,790).
tilt(final(1),die,0). tilt_heading(final(1),die,0).
face_angle(final(1),die,top,0). face_angle(final(1),die,bottom,3142).
face_angle(final(1),die,front,1571). face_angle(final(1),die,back,1571).
face_angle(final(1),die,left,1571). face_angle(final(1),die,right,1571).
lin_vel(final(1),die,0,0,0). speed(final(1),die,0).
ang_vel(final(1),die,0,0,0). ang_speed(final(1),die,0).
xy_area(final(1),die,1600). xy_area(final(1),table,600000).
xy_overlap(final(1),die,table,1600). xy_gap(final(1),die,table,0).
xy_boundary_gap(final(1),die,table,80).

state(final(2)).
position(final(2),die,640,-120,20). euler(final(2),die,1571,0,400).
lowest(final(2),die,0). highest(final(2),die,40).
tilt(final(2),die,1571). tilt_heading(final(2),die,-2000).
face_angle(final(2),die,top,1571). face_angle(final(2),die,bottom,1571).
face_angle(final(2),die,front,1571). face_angle(final(2),die,back,1571).
face_angle(final(2),die,left,3142). face_angle(final(2),die,right,0).
lin_vel(final(2),die,-30,5,0). speed(final(2),die,30).
ang_vel(final(2),die,0,0,250). ang_speed(final(2),die,250).
xy_area(final(2),die,1600). xy_area(final(2),table,600000).
xy_overlap(final(2),die,table,0). xy_gap(final(2),die,table,120).
xy_boundary_gap(final(2),die,table,120).

state(final(3)).
position(final(3),die,-100,60,770). euler(final(3),die,-1571,0,0).
lowest(final(3),die,750). highest(final(3),die,790).
tilt(final(3),die,1571). tilt_heading(final(3),die,-1571).
face_angle(final(3),die,top,1571). face_angle(final(3),die,bottom,1571).
face_angle(final(3),die,front,1571). face_angle(final(3),die,back,1571).
face_angle(final(3),die,left,0). face_angle(final(3),die,right,3142).
lin_vel(final(3),die,0,0,0). speed(final(3),die,0).
ang_vel(final(3),die,0,0,0). ang_speed(final(3),die,0).
xy_area(final(3),die,1600). xy_area(final(3),table,600000).
xy_overlap(final(3),die,table,1600). xy_gap(final(3),die,table,0).
xy_boundary_gap(final(3),die,table,220).
