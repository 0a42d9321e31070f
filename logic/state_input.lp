% =====================================================================
% state_input.lp -- what the aspect files read of a state, from either
% input form of schema.lp.
%
% A state comes as the full form (state(S) plus one fact per
% measurement, schema.lp) or, for the final state final(I) and the start
% initial(I) of a sampled instance, as the one compact fact measured/23
% declared here.  For a full-form state this file derives the tuples
% below; rcc8.lp and the aspect files read these (orientation.lp also
% reads face_angle/4 of a full-form state, whose faces are given by
% name).  The aspect files read a compact state's measured/23 directly,
% one thin rule per reading next to the full-form one, so that a batch
% grounds no tuple atoms for its thousands of compact states; this file
% derives only xy_pair/8 and state_given/1 of them, and
% compact_tuples.lp the other tuples, for a user's own rules (e.g. a
% stricter label_mismatch/2), which can read them for any state:
%   label_mismatch(I,p1) :- instance(I), heights(final(I),_,L,_), L > 800.
%
% The thin rules name every argument of measured/23 they do not read
% (Q1, Q2, ...) instead of writing _: the grounder would project the
% anonymous ones away into an auxiliary atom per state and rule, which
% costs about as much as the tuple atom saved.
%
% Grounding cost: one atom per tuple and state; measured with
% benchmarks/bench_asp.py (docs/decisions.md, "Architecture (issue 10)",
% and "Speed, third pass (issue 16)").
% =====================================================================

% optional inputs (no warning when absent)
#defined measured/23.
#defined state/1.
#defined surface_area/2.

%*! measured(S,X,Y,L,U,T,H,Ft,Fb,Ff,Fk,Fl,Fr,Vx,Vy,Vz,Wx,Wy,Wz,A1,Ov,G,B)
Input, the compact form of state S of object1 (object1/1) over object2
(object2/2): the measurements the vocabulary reads, in one fact (about
seven times less text to parse than the full form).  The labelling batch gives every sampled instance I
(instance/1) this way: its final state S = final(I) and its start
S = initial(I) (start.lp); the example's states come in the full form.
A state is given in one form only.  Arguments, with the full-form fact
each one stands for:
  S        the state (final(I) or initial(I))
  X        x (mm) of object1's origin        position(S,O1,X,_,_)
  Y        y (mm) of object1's origin        position(S,O1,_,Y,_)
  L        lowest marker z (mm)              lowest(S,O1,L)
  U        highest marker z (mm)             highest(S,O1,U)
  T        tilt (mrad)                       tilt(S,O1,T)
  H        tilt heading (mrad)               tilt_heading(S,O1,H)
  Ftop     angle (mrad) of axis top to +z    face_angle(S,O1,top,Ftop)
  Fbottom  angle of axis bottom (-z)         (all six axes, as in the
  Ffront   angle of axis front (+x)           full form; orientation.lp
  Fback    angle of axis back (-x)            decides which count)
  Fleft    angle of axis left (+y)
  Fright   angle of axis right (-y)
  Vx       linear velocity x (mm/s)          lin_vel(S,O1,Vx,_,_)
  Vy       linear velocity y (mm/s)          lin_vel(S,O1,_,Vy,_)
  Vz       linear velocity z (mm/s)          lin_vel(S,O1,_,_,Vz)
  Wx       angular velocity x (mrad/s)       ang_vel(S,O1,Wx,_,_)
  Wy       angular velocity y (mrad/s)       ang_vel(S,O1,_,Wy,_)
  Wz       angular velocity z (mrad/s)       ang_vel(S,O1,_,_,Wz)
  A1       area (mm2) of object1's xy hull   xy_area(S,O1,A1)
  Ov       overlap area (mm2) of the hulls   xy_overlap(S,O1,O2,Ov)
  G        gap (mm) between the hulls        xy_gap(S,O1,O2,G)
  B        gap (mm) between the boundaries   xy_boundary_gap(S,O1,O2,B)
Object2's hull area is surface_area/2.  Not given: z, euler/5, speed/3,
ang_speed/3 (the vocabulary does not read them of a sampled state).
*%

%*! state_given(S)
State S is given, in either form (state/1 or measured/23).
*%
state_given(S) :- state(S).
state_given(S) :- measured(S,X,Y,L,U,T,H,Ft,Fb,Ff,Fk,Fl,Fr,Vx,Vy,Vz,Wx,Wy,Wz,A1,Ov,G,B).

%*! heights(S,O1,L,U)
Object1's lowest marker z is L and its highest U (mm) in state S.
*%
heights(S,O1,L,U) :- state(S), object1(O1), lowest(S,O1,L), highest(S,O1,U).

%*! origin_xy(S,O1,X,Y)
Object1's origin lies at X,Y (mm) in state S.
*%
origin_xy(S,O1,X,Y) :- state(S), object1(O1), position(S,O1,X,Y,_).

%*! tilt_pose(S,O1,T,H)
Object1's tilt is T and its tilt heading H (mrad) in state S.
*%
tilt_pose(S,O1,T,H) :- state(S), object1(O1), tilt(S,O1,T), tilt_heading(S,O1,H).

%*! velocity(S,O1,Vx,Vy,Vz)
Object1's linear velocity (mm/s) in state S.
*%
velocity(S,O1,Vx,Vy,Vz) :- state(S), object1(O1), lin_vel(S,O1,Vx,Vy,Vz).

%*! spin(S,O1,Wx,Wy,Wz)
Object1's angular velocity (mrad/s, about the world axes) in state S.
*%
spin(S,O1,Wx,Wy,Wz) :- state(S), object1(O1), ang_vel(S,O1,Wx,Wy,Wz).

%*! xy_pair(S,O1,O2,A1,A2,Ov,G,B)
All measurements of the xy hulls of object1 (area A1) and object2
(area A2) in state S: overlap area Ov, gap G, boundary gap B (mm, mm2).
*%
xy_pair(S,O1,O2,A1,A2,Ov,G,B) :-
    state(S), object1(O1), object2(O2,_),
    xy_area(S,O1,A1), xy_area(S,O2,A2),
    xy_overlap(S,O1,O2,Ov), xy_gap(S,O1,O2,G),
    xy_boundary_gap(S,O1,O2,B).
xy_pair(S,O1,O2,A1,A2,Ov,G,B) :- object1(O1), object2(O2,_),
    surface_area(O2,A2),
    measured(S,X,Y,L,U,T,H,Ft,Fb,Ff,Fk,Fl,Fr,Vx,Vy,Vz,Wx,Wy,Wz,A1,Ov,G,B).
