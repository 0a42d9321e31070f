% =====================================================================
% angular_velocity.lp -- aspect P5: angular velocity of object1.
%
% Input: spin/5 of state_input.lp (ang_vel/5 of schema.lp, about the
% world axes, or measured/23).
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

%*! spin_band(Sg,Lo,Hi)
An angular component W has sign Sg when Lo <= W <= Hi: 1 when
W > spin_tol, -1 when W < -spin_tol, 0 otherwise (#inf/#sup: unbounded).
*%
spin_band(1,spin_tol+1,#sup).
spin_band(-1,#inf,-spin_tol-1).
spin_band(0,-spin_tol,spin_tol).

%*! ang_sign(S,O1,Sx,Sy,Sz)
Signs (-1, 0, 1) of object1's angular velocity components in state S,
each with the dead band spin_tol; one triple per state.  The number of
spinning axes is |Sx|+|Sy|+|Sz|.
*%
% With spin_tol >= 0 the sign of a component V is
% (|V-t| - |V-t-1| - |V+t| + |V+t+1|) / 2 with t = spin_tol (the first pair of
% absolute values steps from -1 to 1 at V > t, the second at V < -t): one
% atom per state, no join; a negative spin_tol (two signs possible) takes
% the bands
ang_sign(S,O1,Sx,Sy,Sz) :- spin(S,O1,Wx,Wy,Wz), spin_tol >= 0,
    Sx = (|Wx-spin_tol|-|Wx-spin_tol-1|-|Wx+spin_tol|+|Wx+spin_tol+1|)/2,
    Sy = (|Wy-spin_tol|-|Wy-spin_tol-1|-|Wy+spin_tol|+|Wy+spin_tol+1|)/2,
    Sz = (|Wz-spin_tol|-|Wz-spin_tol-1|-|Wz+spin_tol|+|Wz+spin_tol+1|)/2.
ang_sign(S,O1,Sx,Sy,Sz) :- spin(S,O1,Wx,Wy,Wz), spin_tol < 0,
    spin_band(Sx,X1,X2), X1 <= Wx, Wx <= X2,
    spin_band(Sy,Y1,Y2), Y1 <= Wy, Wy <= Y2,
    spin_band(Sz,Z1,Z2), Z1 <= Wz, Wz <= Z2.
% the compact form, read without the spin/5 atom (state_input.lp)
ang_sign(S,O1,Sx,Sy,Sz) :- object1(O1),
    measured(S,Q1,Q2,Q3,Q4,Q5,Q6,Q7,Q8,Q9,Q10,Q11,Q12,Q13,Q14,Q15,Wx,Wy,Wz,Q19,Q20,Q21,Q22),
    spin_tol >= 0,
    Sx = (|Wx-spin_tol|-|Wx-spin_tol-1|-|Wx+spin_tol|+|Wx+spin_tol+1|)/2,
    Sy = (|Wy-spin_tol|-|Wy-spin_tol-1|-|Wy+spin_tol|+|Wy+spin_tol+1|)/2,
    Sz = (|Wz-spin_tol|-|Wz-spin_tol-1|-|Wz+spin_tol|+|Wz+spin_tol+1|)/2.
ang_sign(S,O1,Sx,Sy,Sz) :- object1(O1),
    measured(S,Q1,Q2,Q3,Q4,Q5,Q6,Q7,Q8,Q9,Q10,Q11,Q12,Q13,Q14,Q15,Wx,Wy,Wz,Q19,Q20,Q21,Q22),
    spin_tol < 0,
    spin_band(Sx,X1,X2), X1 <= Wx, Wx <= X2,
    spin_band(Sy,Y1,Y2), Y1 <= Wy, Wy <= Y2,
    spin_band(Sz,Z1,Z2), Z1 <= Wz, Wz <= Z2.

%*! holds(S,p5,P)
P is the angular-velocity predicate of state S (exactly one per state).
*%
%*! vocabulary(Aspect,Name,Arity,Meaning)
Predicate Name/Arity of aspect Aspect belongs to the description
vocabulary; Meaning says what it means (listed by qsrsim vocabulary).
*%
vocabulary(p5,not_rotating,1,"no angular velocity component beyond spin_tol").
holds(S,p5,not_rotating(O)) :- ang_sign(S,O,0,0,0).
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
holds(S,p5,tumbling(O)) :- ang_sign(S,O,Sx,Sy,Sz), |Sx|+|Sy|+|Sz| >= 2.
