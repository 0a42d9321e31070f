% =====================================================================
% limits.lp -- step 2: limits of the twelve release parameters derived
% from the predicates of the example's initial state.
%
% Input: holds(init,_,_) of the description files, the init measurements
% position/5, lowest/3, euler/5, lin_vel/5, ang_vel/5, lin_sign/5 and
% ang_sign/5 (linear_velocity.lp, angular_velocity.lp), the scene facts
% top_height/2, surface_extent/5 and, for containers, floor_height/2,
% interior_extent/5 and footprint_radius/2, param/1 (params.lp) and
% contact_tol (connectedness.lp).  Load with the description files.
%
% Each rule contributes a bound(P,Lo,Hi,Why) naming the init predicate
% Why it comes from; the limit of P is the intersection of its bounds
% (largest Lo, smallest Hi).  An empty intersection, or a parameter with
% no bound at all, gives limit_error(P) instead of limit/3.
% Units: mm (x, y, z), mrad (roll, pitch, yaw), mm/s, mrad/s.
% =====================================================================

%*! edge_margin
Distance (mm) kept from the edges of object2's extent when P1 puts
object1 over or on it.  Default 0: the whole extent.
*%
#const edge_margin = 0.

%*! z_above_lo
Lowest height (mm) of object1's lowest point above object2's top (or
rim) when P1 is over/over_edge.  Default 10.
*%
#const z_above_lo = 10.

#defined interior_extent/5.
#defined footprint_radius/2.

%*! z_above_hi
Highest height (mm) of object1's lowest point above object2's top (or
rim) when P1 is over/over_edge.  Default 60: with the die scene
(restitution 0.2) releases 1-6 cm above the top give about 11 % undesired
outcomes (measured, see docs/decisions.md), near the paper's 7.6 %; a
5-35 cm band gives about half (the die lands on another face).
*%
#const z_above_hi = 60.

%*! pos_band
Half width (mm) of the band around the init position for the other P1
predicates and for a P2 tile outside the extent.  Default 100.
*%
#const pos_band = 100.

%*! tilt_band
Half width (mrad) of roll and pitch around init when a face is up, and
of all three angles for tilted and lying poses.  Default 196 (pi/16).
*%
#const tilt_band = 196.

%*! yaw_band
Half width (mrad) of yaw around init when a face is up.  Default 785
(pi/4), the paper's rule for straight_along_z.
*%
#const yaw_band = 785.

%*! free_band
Half width (mrad) of roll, pitch and yaw around init for an object
without faces (orientation_free).  Default 3142 (pi).
*%
#const free_band = 3142.

%*! rest_vel_band
Half width (mm/s) around 0 for a velocity component at rest at init.
Default 100; with match_init the band is also kept inside the
vocabulary's at-rest band (move_tol), so the start is at rest too.
*%
#const rest_vel_band = 100.

%*! vel_frac
Half width, in percent of the init value, of the band for a moving
velocity component (which keeps its sign).  Default 10.
*%
#const vel_frac = 10.

%*! rest_spin_band
Half width (mrad/s) around 0 for an angular component at rest at init.
Default 500; with match_init also kept inside spin_tol.
*%
#const rest_spin_band = 500.

%*! spin_frac
Half width, in percent of the init value, of the band for a spinning
angular component (which keeps its sign).  Default 10.
*%
#const spin_frac = 10.

%*! match_init
1 (default): keep the limits where S_init's predicates hold: velocity
components at rest within the vocabulary's dead band (move_tol,
spin_tol), moving ones beyond it with their sign, and the release height
measured at object1's lowest point in its sampled orientation
(lowest_limit/2).  0: the bands alone, as in the paper.
*%
#const match_init = 1.

%*! init_pose(O1,X,Y,Z,D)
Object1's init position X,Y,Z (mm) and the height D = Z - lowest of its
origin above its lowest point.
*%
init_pose(O1,X,Y,Z,Z-L) :- object1(O1), position(init,O1,X,Y,Z),
    lowest(init,O1,L).

% --------------------------- P1: x, y, z -----------------------------

%*! p1_placed(Why,O2,B)
The init P1 predicate Why puts object1 above (B = above) or level with
(B = level) object2, with its footprint within object2's.
*%
p1_placed(over(O1,O2),O2,above) :- holds(init,p1,over(O1,O2)).
p1_placed(over_edge(O1,O2),O2,above) :- holds(init,p1,over_edge(O1,O2)).
p1_placed(on(O1,O2),O2,level) :- holds(init,p1,on(O1,O2)).

%*! p1_inside(Why,O2)
The init P1 predicate Why puts object1 inside container O2, whose free
floor (interior_extent/5) and object1's reach (footprint_radius/2) are
measured.
*%
p1_inside(inside(O1,O2),O2) :- holds(init,p1,inside(O1,O2)),
    interior_extent(O2,_,_,_,_), footprint_radius(O1,_).

%*! p1_is_placed(Why)
Why is one of the P1 predicates of p1_placed/3 or p1_inside/2.
*%
p1_is_placed(Why) :- p1_placed(Why,_,_).
p1_is_placed(Why) :- p1_inside(Why,_).

%*! bound(P,Lo,Hi,Why)
The init predicate (or reason) Why bounds parameter P to [Lo,Hi].
*%
bound(x,Xmin+edge_margin,Xmax-edge_margin,Why) :- p1_placed(Why,O2,_),
    surface_extent(O2,Xmin,Xmax,_,_).
bound(y,Ymin+edge_margin,Ymax-edge_margin,Why) :- p1_placed(Why,O2,_),
    surface_extent(O2,_,_,Ymin,Ymax).
bound(z,H+D+z_above_lo,H+D+z_above_hi,Why) :- p1_placed(Why,O2,above),
    top_height(O2,H), init_pose(_,_,_,_,D).
bound(z,H+D,H+D+contact_tol,Why) :- p1_placed(Why,O2,level),
    top_height(O2,H), init_pose(_,_,_,_,D).
%*! lowest_limit(Lo,Hi)
With match_init, the sampler draws the height of object1's lowest point
in [Lo,Hi] (mm) and puts the origin above it for each sampled
orientation, so no start lies inside object2 however it is tilted; the
z limit then spans what those orientations need.
*%
lowest_limit(H+z_above_lo,H+z_above_hi) :- match_init = 1,
    p1_placed(_,O2,above), top_height(O2,H).
lowest_limit(H,H+contact_tol) :- match_init = 1, p1_placed(_,O2,level),
    top_height(O2,H), not p1_placed(_,O2,above).

%*! xy_outline(O2,M)
x and y come from object2's extent (P1 puts object1 over or on it): the
sampler keeps the origin inside object2's surface outline shrunk by
M = edge_margin (mm), not only inside the extent's box.
*%
xy_outline(O2,edge_margin) :- p1_placed(_,O2,_).

% inside a container: x, y within its free floor, kept object1's reach R
% (footprint_radius/2, its farthest point from its origin) from the
% floor's edges, so that no orientation puts it into a wall; the lowest
% point between the floor plus z_above_lo and just under the rim (the
% in_band of connectedness.lp: below R - contact_tol), as for over
bound(x,X0+R,X1-R,Why) :- p1_inside(Why,O2), interior_extent(O2,X0,X1,_,_),
    footprint_radius(_,R).
bound(y,Y0+R,Y1-R,Why) :- p1_inside(Why,O2), interior_extent(O2,_,_,Y0,Y1),
    footprint_radius(_,R).
bound(z,F+D+z_above_lo,H+D-contact_tol-1,Why) :- p1_inside(Why,O2),
    floor_height(O2,F), top_height(O2,H), init_pose(_,_,_,_,D).
lowest_limit(F+z_above_lo,H-contact_tol-1) :- match_init = 1, p1_inside(_,O2),
    floor_height(O2,F), top_height(O2,H).

%*! xy_interior(O2,M)
x and y come from container O2's free floor: the sampler keeps the
origin inside its outline shrunk by M (mm, object1's reach).
*%
xy_interior(O2,R) :- p1_inside(_,O2), footprint_radius(_,R).

% every other P1 predicate: a box around the init position
bound(x,X-pos_band,X+pos_band,Why) :- holds(init,p1,Why),
    not p1_is_placed(Why), init_pose(_,X,_,_,_).
bound(y,Y-pos_band,Y+pos_band,Why) :- holds(init,p1,Why),
    not p1_is_placed(Why), init_pose(_,_,Y,_,_).
bound(z,Z-pos_band,Z+pos_band,Why) :- holds(init,p1,Why),
    not p1_is_placed(Why), init_pose(_,_,_,Z,_).

% --------------------------- P2: x, y --------------------------------

%*! p2_tile(Why,O2,C,R)
The init P2 predicate Why is the tile of column C (west, mid, east) and
row R (south, mid, north) of object2's direction grid.
*%
p2_tile(north_of(O1,O2),O2,mid,north) :- holds(init,p2,north_of(O1,O2)).
p2_tile(south_of(O1,O2),O2,mid,south) :- holds(init,p2,south_of(O1,O2)).
p2_tile(east_of(O1,O2),O2,east,mid) :- holds(init,p2,east_of(O1,O2)).
p2_tile(west_of(O1,O2),O2,west,mid) :- holds(init,p2,west_of(O1,O2)).
p2_tile(northeast_of(O1,O2),O2,east,north) :-
    holds(init,p2,northeast_of(O1,O2)).
p2_tile(northwest_of(O1,O2),O2,west,north) :-
    holds(init,p2,northwest_of(O1,O2)).
p2_tile(southeast_of(O1,O2),O2,east,south) :-
    holds(init,p2,southeast_of(O1,O2)).
p2_tile(southwest_of(O1,O2),O2,west,south) :-
    holds(init,p2,southwest_of(O1,O2)).
p2_tile(central_to(O1,O2),O2,mid,mid) :- holds(init,p2,central_to(O1,O2)).

% middle band: the extent
bound(x,Xmin,Xmax,Why) :- p2_tile(Why,O2,mid,_),
    surface_extent(O2,Xmin,Xmax,_,_).
bound(y,Ymin,Ymax,Why) :- p2_tile(Why,O2,_,mid),
    surface_extent(O2,_,_,Ymin,Ymax).
% outside in x: from pos_band beyond the init position up to the extent
bound(x,X-pos_band,Xmin,Why) :- p2_tile(Why,O2,west,_),
    surface_extent(O2,Xmin,_,_,_), init_pose(_,X,_,_,_),
    Xmin <= X + pos_band.
bound(x,X-pos_band,X+pos_band,Why) :- p2_tile(Why,O2,west,_),
    surface_extent(O2,Xmin,_,_,_), init_pose(_,X,_,_,_),
    Xmin > X + pos_band.
bound(x,Xmax,X+pos_band,Why) :- p2_tile(Why,O2,east,_),
    surface_extent(O2,_,Xmax,_,_), init_pose(_,X,_,_,_),
    Xmax >= X - pos_band.
bound(x,X-pos_band,X+pos_band,Why) :- p2_tile(Why,O2,east,_),
    surface_extent(O2,_,Xmax,_,_), init_pose(_,X,_,_,_),
    Xmax < X - pos_band.
% outside in y: likewise
bound(y,Y-pos_band,Ymin,Why) :- p2_tile(Why,O2,_,south),
    surface_extent(O2,_,_,Ymin,_), init_pose(_,_,Y,_,_),
    Ymin <= Y + pos_band.
bound(y,Y-pos_band,Y+pos_band,Why) :- p2_tile(Why,O2,_,south),
    surface_extent(O2,_,_,Ymin,_), init_pose(_,_,Y,_,_),
    Ymin > Y + pos_band.
bound(y,Ymax,Y+pos_band,Why) :- p2_tile(Why,O2,_,north),
    surface_extent(O2,_,_,_,Ymax), init_pose(_,_,Y,_,_),
    Ymax >= Y - pos_band.
bound(y,Y-pos_band,Y+pos_band,Why) :- p2_tile(Why,O2,_,north),
    surface_extent(O2,_,_,_,Ymax), init_pose(_,_,Y,_,_),
    Ymax < Y - pos_band.

% --------------------------- P3: roll, pitch, yaw --------------------

%*! p3_kind(Why,K)
The init P3 predicate Why is of kind K: face_up (a face points up),
free (no faces) or tilted (every other P3 predicate: tilted_* and
lying_on_side).
*%
p3_kind(straight_along_z(O1),face_up) :- holds(init,p3,straight_along_z(O1)).
p3_kind(upside_down(O1),face_up) :- holds(init,p3,upside_down(O1)).
p3_kind(front_up(O1),face_up) :- holds(init,p3,front_up(O1)).
p3_kind(back_up(O1),face_up) :- holds(init,p3,back_up(O1)).
p3_kind(left_up(O1),face_up) :- holds(init,p3,left_up(O1)).
p3_kind(right_up(O1),face_up) :- holds(init,p3,right_up(O1)).
p3_kind(orientation_free(O1),free) :- holds(init,p3,orientation_free(O1)).

%*! p3_special(Why)
Why is a face_up or free P3 predicate.
*%
p3_special(Why) :- p3_kind(Why,face_up).
p3_special(Why) :- p3_kind(Why,free).
p3_kind(Why,tilted) :- holds(init,p3,Why), not p3_special(Why).

%*! angle_band(K,Angle,W)
Half width W (mrad) around init of Angle (roll, pitch, yaw) for P3 kind K.
*%
angle_band(face_up,roll,tilt_band). angle_band(face_up,pitch,tilt_band).
angle_band(face_up,yaw,yaw_band).
angle_band(free,roll,free_band). angle_band(free,pitch,free_band).
angle_band(free,yaw,free_band).
angle_band(tilted,roll,tilt_band). angle_band(tilted,pitch,tilt_band).
angle_band(tilted,yaw,tilt_band).

%*! init_angle(Angle,V)
Init value V (mrad) of Euler angle Angle (roll, pitch, yaw) of object1.
*%
init_angle(roll,R) :- object1(O1), euler(init,O1,R,_,_).
init_angle(pitch,P) :- object1(O1), euler(init,O1,_,P,_).
init_angle(yaw,Y) :- object1(O1), euler(init,O1,_,_,Y).

bound(A,V-W,V+W,Why) :- p3_kind(Why,K), angle_band(K,A,W), init_angle(A,V).

% --------------------------- P4, P5: velocities ----------------------

%*! rate(P,Aspect,V,Sg)
Velocity parameter P (vx..wz) of aspect Aspect has init value V and
init sign Sg (lin_sign/5, ang_sign/5).
*%
rate(vx,p4,V,Sg) :- object1(O1), lin_vel(init,O1,V,_,_),
    lin_sign(init,O1,Sg,_,_).
rate(vy,p4,V,Sg) :- object1(O1), lin_vel(init,O1,_,V,_),
    lin_sign(init,O1,_,Sg,_).
rate(vz,p4,V,Sg) :- object1(O1), lin_vel(init,O1,_,_,V),
    lin_sign(init,O1,_,_,Sg).
rate(wx,p5,V,Sg) :- object1(O1), ang_vel(init,O1,V,_,_),
    ang_sign(init,O1,Sg,_,_).
rate(wy,p5,V,Sg) :- object1(O1), ang_vel(init,O1,_,V,_),
    ang_sign(init,O1,_,Sg,_).
rate(wz,p5,V,Sg) :- object1(O1), ang_vel(init,O1,_,_,V),
    ang_sign(init,O1,_,_,Sg).

%*! rate_band(Aspect,Rest,Frac)
Aspect's rest band Rest around 0 and moving band Frac (percent).
*%
rate_band(p4,rest_vel_band,vel_frac).
rate_band(p5,rest_spin_band,spin_frac).

% at rest along the axis: a small band around 0
bound(P,-Rest,Rest,Why) :- rate(P,A,_,0), rate_band(A,Rest,_),
    holds(init,A,Why).
% moving along the axis: keep the sign, a band around the init value
bound(P,V-|V|*F/100,V+|V|*F/100,Why) :- rate(P,A,V,Sg), Sg != 0,
    rate_band(A,_,F), holds(init,A,Why).

%*! dead_band(Aspect,T)
The vocabulary's dead band T of a velocity component of Aspect: within
+-T a component has sign 0 (move_tol for p4, spin_tol for p5).
*%
dead_band(p4,move_tol). dead_band(p5,spin_tol).

% match_init: the sign of every component stays the one of init
bound(P,-T,T,Why) :- match_init = 1, rate(P,A,_,0), dead_band(A,T),
    holds(init,A,Why).
bound(P,T+1,#sup,Why) :- match_init = 1, rate(P,A,_,1), dead_band(A,T),
    holds(init,A,Why).
bound(P,#inf,-T-1,Why) :- match_init = 1, rate(P,A,_,-1), dead_band(A,T),
    holds(init,A,Why).

% --------------------------- intersection ----------------------------

%*! has_bound(P)
Some rule bounds parameter P.
*%
has_bound(P) :- bound(P,_,_,_).

%*! limit_range(P,Lo,Hi)
Intersection [Lo,Hi] of all bounds of P (possibly empty: Lo > Hi).
*%
limit_range(P,Lo,Hi) :- param(P), has_bound(P),
    Lo = #max{ L,H,W : bound(P,L,H,W) },
    Hi = #min{ H,L,W : bound(P,L,H,W) }.

%*! limit(P,Lo,Hi)
Release parameter P is sampled in [Lo,Hi] (mm, mrad, mm/s, mrad/s).
*%
limit(P,Lo,Hi) :- limit_range(P,Lo,Hi), Lo <= Hi.

%*! limit_error(P)
Parameter P has no limit: its bounds do not intersect, or no init
predicate bounds it.
*%
limit_error(P) :- limit_range(P,Lo,Hi), Lo > Hi.
limit_error(P) :- param(P), not has_bound(P).
