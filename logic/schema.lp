% =====================================================================
% schema.lp -- the input interface of the description vocabulary.
%
% Python (src/qsrsim/describe/schema.py) measures a scene and its states and
% writes only the integer facts listed here; every qualitative predicate
% is decided by the other files of logic/.  Units: millimetres (mm),
% square millimetres (mm2), milliradians (mrad), mm/s and mrad/s.
%
% A state term S is one of
%   init          the initial state of the example simulation
%   goal          the final state of the example simulation
%   initial(I)    the initial state of sampled instance I
%   final(I)      the final state of sampled instance I
%
% A state comes in one of two forms.  The full form is state(S) plus the
% measurement facts below, at most one fact per measurement, state and
% object (Python writes it for init and goal; qsrsim describe --facts
% writes it).  The compact form measured/23 (state_input.lp) carries in
% one fact what the description vocabulary reads of a state; Python
% writes it for the starts initial(I) and for the final states
% of a labelled batch, where parsing dominates.  Both forms give the same
% holds/3 for the same measurements.
% =====================================================================

% --------------------------- scene facts -----------------------------

%*! object1(O1)
The manipulated (released) object, e.g. object1(die).
*%

%*! object2(O2,Kind)
The object released over; Kind is support (a table) or container (a basket).
*%

%*! action(A)
Name of the planning operator being made safe, e.g. action(release).
*%

%*! has_face(O1,F)
Object1 carries markers labelled with local face F
(top +z, bottom -z, front +x, back -x, left +y, right -y).
An object with no has_face/2 fact (a sphere) has no distinguished face.
*%

%*! radius_spread(O1,P)
Spread of the distances of object1's convex hull vertices from the
hull's centroid: (largest - smallest) / largest, in permille (0 for a
sphere).
*%

%*! top_height(O2,H)
Height (mm) of object2's concerned surface: the table top of a support,
the rim of a container.
*%

%*! floor_height(O2,H)
Height (mm) of the inner floor of a container (containers only).
*%

%*! interior_extent(O2,Xmin,Xmax,Ymin,Ymax)
Axis-aligned xy bounding box (mm) of a container's free floor: its
floor's outline less the walls above it (containers only).
*%

%*! footprint_radius(O1,R)
Distance (mm, rounded up) of object1's farthest hull point from its
origin: how far it reaches in xy in any orientation (given with
interior_extent/5).
*%

%*! surface_extent(O2,Xmin,Xmax,Ymin,Ymax)
Axis-aligned xy bounding box (mm) of object2's surface markers.
*%

%*! ground_height(H)
Height (mm) of the world floor (0).
*%

%*! half_size(O1,Hx,Hy,Hz)
Half extents (mm) of object1's markers along its local axes.
*%

%*! surface_area(O2,A)
Area (mm2) of the convex hull of the xy projection of object2's surface
markers.  Object2 does not move, so this is xy_area(S,O2,A) of every
state; the compact form measured/23 (state_input.lp) takes it
from here.
*%

% --------------------------- state facts -----------------------------

%*! state(S)
S is a state to describe.
*%

%*! instance(I)
I is a sampled instance to label (its states are initial(I), final(I)).
*%

%*! position(S,O1,X,Y,Z)
World position (mm) of object1's frame origin.
*%

%*! euler(S,O1,R,P,Y)
Roll, pitch, yaw (mrad, pybullet Euler convention) of object1.
*%

%*! lowest(S,O1,Z)
Lowest marker z (mm) of object1.
*%

%*! highest(S,O1,Z)
Highest marker z (mm) of object1.
*%

%*! tilt(S,O1,A)
Angle (mrad, 0..3142) between object1's local +z axis and world +z.
*%

%*! tilt_heading(S,O1,H)
Heading (mrad, -3141..3142, atan2 of y over x) of the xy projection of
object1's local +z axis; 0 when that projection is shorter than 1e-9.
*%

%*! face_angle(S,O1,F,A)
Angle (mrad, 0..3142) between object1's local axis named by face F and
world +z, for each of the six axes (top +z, bottom -z, front +x, back -x,
left +y, right -y), whether or not a flat face lies there
(orientation.lp decides which axes count).
*%

%*! lin_vel(S,O1,Vx,Vy,Vz)
Linear velocity (mm/s) of object1.
*%

%*! speed(S,O1,V)
Norm (mm/s) of the linear velocity.
*%

%*! ang_vel(S,O1,Wx,Wy,Wz)
Angular velocity (mrad/s) of object1 about the world axes.
*%

%*! ang_speed(S,O1,W)
Norm (mrad/s) of the angular velocity.
*%

%*! xy_area(S,O,A)
Area (mm2) of the convex hull of the xy projection of O's markers
(object1: all its markers; object2: its surface markers).
*%

%*! xy_overlap(S,O1,O2,A)
Area (mm2) of the intersection of the two xy hulls.
*%

%*! xy_gap(S,O1,O2,D)
Distance (mm) between the two xy hulls; 0 when they meet.
*%

%*! xy_boundary_gap(S,O1,O2,D)
Distance (mm) between the boundaries of the two xy hulls; 0 when the
boundaries touch or cross.
*%

% ----------------------- compact final states -------------------------
% measured/23, the compact form of a state (final(I), initial(I)), is
% declared argument by argument in state_input.lp, which also derives
% from either form what the vocabulary reads.
