% Golden instance: a ball (radius 40 mm, no faces) thrown from 800 mm west
% of a basket (rim 300 mm, floor 20 mm) at 2 m/s east and 1.5 m/s up; it
% ends inside the basket.  Instance 1 bounces out and rolls on the floor
% east of the basket (undesired: P1); instance 2 ends inside (desired).
% Labels compare P1 only (user_label_aspect replaces the default p1, p3).
object1(ball). object2(basket,container). action(release).
top_height(basket,300). floor_height(basket,20).
surface_extent(basket,-200,200,-150,150).
ground_height(0). half_size(ball,40,40,40).
user_label_aspect(p1).

state(init).
position(init,ball,-800,0,1000). euler(init,ball,0,0,0).
lowest(init,ball,960). highest(init,ball,1040).
tilt(init,ball,0). tilt_heading(init,ball,0).
lin_vel(init,ball,2000,0,1500). speed(init,ball,2500).
ang_vel(init,ball,0,0,0). ang_speed(init,ball,0).
xy_area(init,ball,5000). xy_area(init,basket,120000).
xy_overlap(init,ball,basket,0). xy_gap(init,ball,basket,560).
xy_boundary_gap(init,ball,basket,560).

state(goal).
position(goal,ball,30,-10,60). euler(goal,ball,900,-300,2000).
lowest(goal,ball,20). highest(goal,ball,100).
tilt(goal,ball,1100). tilt_heading(goal,ball,500).
lin_vel(goal,ball,0,0,0). speed(goal,ball,0).
ang_vel(goal,ball,0,0,0). ang_speed(goal,ball,0).
xy_area(goal,ball,5000). xy_area(goal,basket,120000).
xy_overlap(goal,ball,basket,5000). xy_gap(goal,ball,basket,0).
xy_boundary_gap(goal,ball,basket,110).

instance(1). instance(2).

state(final(1)).
position(final(1),ball,700,40,40). euler(final(1),ball,0,1200,0).
lowest(final(1),ball,0). highest(final(1),ball,80).
tilt(final(1),ball,1200). tilt_heading(final(1),ball,0).
lin_vel(final(1),ball,150,0,0). speed(final(1),ball,150).
ang_vel(final(1),ball,0,3750,0). ang_speed(final(1),ball,3750).
xy_area(final(1),ball,5000). xy_area(final(1),basket,120000).
xy_overlap(final(1),ball,basket,0). xy_gap(final(1),ball,basket,460).
xy_boundary_gap(final(1),ball,basket,460).

state(final(2)).
position(final(2),ball,-120,80,60). euler(final(2),ball,10,20,30).
lowest(final(2),ball,20). highest(final(2),ball,100).
tilt(final(2),ball,25). tilt_heading(final(2),ball,0).
lin_vel(final(2),ball,0,0,0). speed(final(2),ball,0).
ang_vel(final(2),ball,0,0,-400). ang_speed(final(2),ball,400).
xy_area(final(2),ball,5000). xy_area(final(2),basket,120000).
xy_overlap(final(2),ball,basket,5000). xy_gap(final(2),ball,basket,0).
xy_boundary_gap(final(2),ball,basket,30).
