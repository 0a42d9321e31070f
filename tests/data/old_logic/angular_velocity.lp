% =====================================================================
% angular_velocity.lp -- aspect P5: angular velocity of object1.
%
% Input (schema.lp): state/1, object1/1, ang_vel/5 (about world axes).
%
% Each component gets a sign with the dead band spin_tol.  No spinning
% component: not_rotating; exactly one: rotating_pos_<axis> or
% rotating_neg_<axis> (right-hand sense about the world axis: pos_z is
% counter-clockwise seen from above); two or three: tumbling.  The
% cases split the 27 sign triples, so exactly one holds(S,p5,_) per
% state.
% =====================================================================

%*! spin_tol
Angular speed (mrad/s) a component must exceed (in absolute value) to
count as rotation about that axis.  Default 200.
*%
#const spin_tol = 200.

%*! ang_component(S,O1,K,W)
Component K (x, y, z) of object1's angular velocity in state S is W mrad/s.
*%
ang_component(S,O1,x,W) :- state(S), object1(O1), ang_vel(S,O1,W,_,_).
ang_component(S,O1,y,W) :- state(S), object1(O1), ang_vel(S,O1,_,W,_).
ang_component(S,O1,z,W) :- state(S), object1(O1), ang_vel(S,O1,_,_,W).

%*! ang_component_sign(S,O1,K,Sg)
Sign Sg (-1, 0, 1) of angular component K with the dead band spin_tol.
*%
ang_component_sign(S,O1,K,1) :- ang_component(S,O1,K,W), W > spin_tol.
ang_component_sign(S,O1,K,-1) :- ang_component(S,O1,K,W), W < -spin_tol.
ang_component_sign(S,O1,K,0) :- ang_component(S,O1,K,W), W >= -spin_tol,
    W <= spin_tol.

%*! ang_sign(S,O1,Sx,Sy,Sz)
Signs (-1, 0, 1) of object1's angular velocity components in state S,
each with the dead band spin_tol; one triple per state.
*%
ang_sign(S,O1,Sx,Sy,Sz) :- ang_component_sign(S,O1,x,Sx),
    ang_component_sign(S,O1,y,Sy), ang_component_sign(S,O1,z,Sz).

%*! spinning_axes(S,O1,N)
N (0..3) components of object1's angular velocity are beyond spin_tol.
*%
spinning_axes(S,O1,|Sx|+|Sy|+|Sz|) :- ang_sign(S,O1,Sx,Sy,Sz).

%*! holds(S,p5,P)
P is the angular-velocity predicate of state S (exactly one per state).
*%
%*! vocabulary(Aspect,Name,Arity,Meaning)
Predicate Name/Arity of aspect Aspect belongs to the description
vocabulary; Meaning says what it means (listed by qsrsim vocabulary).
*%
vocabulary(p5,not_rotating,1,"no angular velocity component beyond spin_tol").
holds(S,p5,not_rotating(O)) :- spinning_axes(S,O,0).
vocabulary(p5,rotating_pos_x,1,"spinning about world +x only (right-hand sense)").
holds(S,p5,rotating_pos_x(O)) :- ang_sign(S,O,1,0,0).
vocabulary(p5,rotating_neg_x,1,"spinning about world -x only").
holds(S,p5,rotating_neg_x(O)) :- ang_sign(S,O,-1,0,0).
vocabulary(p5,rotating_pos_y,1,"spinning about world +y only (right-hand sense)").
holds(S,p5,rotating_pos_y(O)) :- ang_sign(S,O,0,1,0).
vocabulary(p5,rotating_neg_y,1,"spinning about world -y only").
holds(S,p5,rotating_neg_y(O)) :- ang_sign(S,O,0,-1,0).
vocabulary(p5,rotating_pos_z,1,"spinning about world +z only (counter-clockwise seen from above)").
holds(S,p5,rotating_pos_z(O)) :- ang_sign(S,O,0,0,1).
vocabulary(p5,rotating_neg_z,1,"spinning about world -z only (clockwise seen from above)").
holds(S,p5,rotating_neg_z(O)) :- ang_sign(S,O,0,0,-1).
vocabulary(p5,tumbling,1,"spinning about two or three world axes at once").
holds(S,p5,tumbling(O)) :- spinning_axes(S,O,N), N >= 2.
