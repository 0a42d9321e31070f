% =====================================================================
% compact_tuples.lp -- the tuples of state_input.lp for the compact
% states (measured/23), for rules of your own.
%
% The vocabulary reads a compact state's measured/23 directly (one atom
% per state instead of one per tuple: the labelling batch grounds about
% a fifth fewer atoms, docs/decisions.md "Speed, third pass (issue 16)"),
% so these tuples are not needed to describe it.  They are for rules of
% a user's own (a scene's `logic = [...]` files), which read any state
% through the same tuples as a full-form one:
%   label_mismatch(I,p1) :- instance(I), origin_xy(final(I),_,X,_), X > 0.
% Loaded with the description and label files (DESCRIPTION_FILES,
% LABEL_FILES of qsrsim.describe.vocabulary), and by the labelling batch
% whenever the scene has files of its own.  xy_pair/8 and state_given/1
% of a compact state are derived by state_input.lp itself (rcc8.lp and
% start.lp read them).
% =====================================================================

#defined measured/23.

%*! heights(S,O1,L,U)
Object1's lowest marker z is L and its highest U (mm) in the compact
state S (state_input.lp derives it of a full-form state).
*%
heights(S,O1,L,U) :- object1(O1),
    measured(S,X,Y,L,U,T,H,Ft,Fb,Ff,Fk,Fl,Fr,Vx,Vy,Vz,Wx,Wy,Wz,A1,Ov,G,B).

%*! origin_xy(S,O1,X,Y)
Object1's origin lies at X,Y (mm) in the compact state S.
*%
origin_xy(S,O1,X,Y) :- object1(O1),
    measured(S,X,Y,L,U,T,H,Ft,Fb,Ff,Fk,Fl,Fr,Vx,Vy,Vz,Wx,Wy,Wz,A1,Ov,G,B).

%*! tilt_pose(S,O1,T,H)
Object1's tilt is T and its tilt heading H (mrad) in the compact state S.
*%
tilt_pose(S,O1,T,H) :- object1(O1),
    measured(S,X,Y,L,U,T,H,Ft,Fb,Ff,Fk,Fl,Fr,Vx,Vy,Vz,Wx,Wy,Wz,A1,Ov,G,B).

%*! velocity(S,O1,Vx,Vy,Vz)
Object1's linear velocity (mm/s) in the compact state S.
*%
velocity(S,O1,Vx,Vy,Vz) :- object1(O1),
    measured(S,X,Y,L,U,T,H,Ft,Fb,Ff,Fk,Fl,Fr,Vx,Vy,Vz,Wx,Wy,Wz,A1,Ov,G,B).

%*! spin(S,O1,Wx,Wy,Wz)
Object1's angular velocity (mrad/s, about the world axes) in the compact
state S.
*%
spin(S,O1,Wx,Wy,Wz) :- object1(O1),
    measured(S,X,Y,L,U,T,H,Ft,Fb,Ff,Fk,Fl,Fr,Vx,Vy,Vz,Wx,Wy,Wz,A1,Ov,G,B).

%*! face_angles(S,O1,Ftop,Fbottom,Ffront,Fback,Fleft,Fright)
The angles (mrad) of object1's six local axes to +z in the compact state
S (measured/23), in this order.  A full-form state gives face_angle/4
per face instead.
*%
face_angles(S,O1,Ft,Fb,Ff,Fk,Fl,Fr) :- object1(O1),
    measured(S,X,Y,L,U,T,H,Ft,Fb,Ff,Fk,Fl,Fr,Vx,Vy,Vz,Wx,Wy,Wz,A1,Ov,G,B).
