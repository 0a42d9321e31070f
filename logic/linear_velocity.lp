% =====================================================================
% linear_velocity.lp -- aspect P4: linear velocity of object1.
%
% Input: velocity/5 of state_input.lp (lin_vel/5 of schema.lp, or
% measured/23).
%
% Each world component of the velocity gets a sign: +1 when it exceeds
% move_tol, -1 when it is below -move_tol, 0 otherwise.  The 27 sign
% triples are the 27 predicates (x east, y north, z up), so exactly one
% holds(S,p4,_) per state:
%   (0,0,0) at_rest; (0,0,-1) falling; (0,0,1) rising;
%   (Sx,Sy,0) moving_<dir>; (Sx,Sy,-1) falling_<dir>;
%   (Sx,Sy,1) rising_<dir>, where <dir> is the compass direction of
%   (Sx,Sy) != (0,0): east, west, north, south, northeast, ...
% =====================================================================

%*! move_tol
Speed (mm/s) a velocity component must exceed (in absolute value) to
count as motion along that axis.  Default 20.
*%
#const move_tol = 20.

%*! move_band(Sg,Lo,Hi)
A velocity component V has sign Sg when Lo <= V <= Hi: 1 when
V > move_tol, -1 when V < -move_tol, 0 otherwise (#inf/#sup: unbounded).
*%
move_band(1,move_tol+1,#sup).
move_band(-1,#inf,-move_tol-1).
move_band(0,-move_tol,move_tol).

%*! lin_sign(S,O1,Sx,Sy,Sz)
Signs (-1, 0, 1) of object1's linear velocity components in state S,
each with the dead band move_tol; one triple per state.
*%
% With move_tol >= 0 the sign of a component V is
% (|V-t| - |V-t-1| - |V+t| + |V+t+1|) / 2 with t = move_tol (the first pair of
% absolute values steps from -1 to 1 at V > t, the second at V < -t): one
% atom per state, no join; a negative move_tol (two signs possible) takes
% the bands
lin_sign(S,O1,Sx,Sy,Sz) :- velocity(S,O1,Vx,Vy,Vz), move_tol >= 0,
    Sx = (|Vx-move_tol|-|Vx-move_tol-1|-|Vx+move_tol|+|Vx+move_tol+1|)/2,
    Sy = (|Vy-move_tol|-|Vy-move_tol-1|-|Vy+move_tol|+|Vy+move_tol+1|)/2,
    Sz = (|Vz-move_tol|-|Vz-move_tol-1|-|Vz+move_tol|+|Vz+move_tol+1|)/2.
lin_sign(S,O1,Sx,Sy,Sz) :- velocity(S,O1,Vx,Vy,Vz), move_tol < 0,
    move_band(Sx,X1,X2), X1 <= Vx, Vx <= X2,
    move_band(Sy,Y1,Y2), Y1 <= Vy, Vy <= Y2,
    move_band(Sz,Z1,Z2), Z1 <= Vz, Vz <= Z2.
% the compact form, read without the velocity/5 atom (state_input.lp)
lin_sign(S,O1,Sx,Sy,Sz) :- object1(O1),
    measured(S,Q1,Q2,Q3,Q4,Q5,Q6,Q7,Q8,Q9,Q10,Q11,Q12,Vx,Vy,Vz,Q16,Q17,Q18,Q19,Q20,Q21,Q22),
    move_tol >= 0,
    Sx = (|Vx-move_tol|-|Vx-move_tol-1|-|Vx+move_tol|+|Vx+move_tol+1|)/2,
    Sy = (|Vy-move_tol|-|Vy-move_tol-1|-|Vy+move_tol|+|Vy+move_tol+1|)/2,
    Sz = (|Vz-move_tol|-|Vz-move_tol-1|-|Vz+move_tol|+|Vz+move_tol+1|)/2.
lin_sign(S,O1,Sx,Sy,Sz) :- object1(O1),
    measured(S,Q1,Q2,Q3,Q4,Q5,Q6,Q7,Q8,Q9,Q10,Q11,Q12,Vx,Vy,Vz,Q16,Q17,Q18,Q19,Q20,Q21,Q22),
    move_tol < 0,
    move_band(Sx,X1,X2), X1 <= Vx, Vx <= X2,
    move_band(Sy,Y1,Y2), Y1 <= Vy, Vy <= Y2,
    move_band(Sz,Z1,Z2), Z1 <= Vz, Vz <= Z2.

%*! holds(S,p4,P)
P is the linear-velocity predicate of state S (exactly one per state).
*%
%*! vocabulary(Aspect,Name,Arity,Meaning)
Predicate Name/Arity of aspect Aspect belongs to the description
vocabulary; Meaning says what it means (listed by qsrsim vocabulary).
*%
vocabulary(p4,at_rest,1,"no velocity component beyond move_tol").
holds(S,p4,at_rest(O)) :- lin_sign(S,O,0,0,0).
vocabulary(p4,falling,1,"moving straight down").
holds(S,p4,falling(O)) :- lin_sign(S,O,0,0,-1).
vocabulary(p4,rising,1,"moving straight up").
holds(S,p4,rising(O)) :- lin_sign(S,O,0,0,1).

% --- horizontal motion (no vertical component) -----------------------
vocabulary(p4,moving_east,1,"moving horizontally towards +x").
holds(S,p4,moving_east(O)) :- lin_sign(S,O,1,0,0).
vocabulary(p4,moving_west,1,"moving horizontally towards -x").
holds(S,p4,moving_west(O)) :- lin_sign(S,O,-1,0,0).
vocabulary(p4,moving_north,1,"moving horizontally towards +y").
holds(S,p4,moving_north(O)) :- lin_sign(S,O,0,1,0).
vocabulary(p4,moving_south,1,"moving horizontally towards -y").
holds(S,p4,moving_south(O)) :- lin_sign(S,O,0,-1,0).
vocabulary(p4,moving_northeast,1,"moving horizontally towards +x and +y").
holds(S,p4,moving_northeast(O)) :- lin_sign(S,O,1,1,0).
vocabulary(p4,moving_northwest,1,"moving horizontally towards -x and +y").
holds(S,p4,moving_northwest(O)) :- lin_sign(S,O,-1,1,0).
vocabulary(p4,moving_southeast,1,"moving horizontally towards +x and -y").
holds(S,p4,moving_southeast(O)) :- lin_sign(S,O,1,-1,0).
vocabulary(p4,moving_southwest,1,"moving horizontally towards -x and -y").
holds(S,p4,moving_southwest(O)) :- lin_sign(S,O,-1,-1,0).

% --- moving down and sideways ----------------------------------------
vocabulary(p4,falling_east,1,"moving down and towards +x").
holds(S,p4,falling_east(O)) :- lin_sign(S,O,1,0,-1).
vocabulary(p4,falling_west,1,"moving down and towards -x").
holds(S,p4,falling_west(O)) :- lin_sign(S,O,-1,0,-1).
vocabulary(p4,falling_north,1,"moving down and towards +y").
holds(S,p4,falling_north(O)) :- lin_sign(S,O,0,1,-1).
vocabulary(p4,falling_south,1,"moving down and towards -y").
holds(S,p4,falling_south(O)) :- lin_sign(S,O,0,-1,-1).
vocabulary(p4,falling_northeast,1,"moving down and towards +x and +y").
holds(S,p4,falling_northeast(O)) :- lin_sign(S,O,1,1,-1).
vocabulary(p4,falling_northwest,1,"moving down and towards -x and +y").
holds(S,p4,falling_northwest(O)) :- lin_sign(S,O,-1,1,-1).
vocabulary(p4,falling_southeast,1,"moving down and towards +x and -y").
holds(S,p4,falling_southeast(O)) :- lin_sign(S,O,1,-1,-1).
vocabulary(p4,falling_southwest,1,"moving down and towards -x and -y").
holds(S,p4,falling_southwest(O)) :- lin_sign(S,O,-1,-1,-1).

% --- moving up and sideways ------------------------------------------
vocabulary(p4,rising_east,1,"moving up and towards +x").
holds(S,p4,rising_east(O)) :- lin_sign(S,O,1,0,1).
vocabulary(p4,rising_west,1,"moving up and towards -x").
holds(S,p4,rising_west(O)) :- lin_sign(S,O,-1,0,1).
vocabulary(p4,rising_north,1,"moving up and towards +y").
holds(S,p4,rising_north(O)) :- lin_sign(S,O,0,1,1).
vocabulary(p4,rising_south,1,"moving up and towards -y").
holds(S,p4,rising_south(O)) :- lin_sign(S,O,0,-1,1).
vocabulary(p4,rising_northeast,1,"moving up and towards +x and +y").
holds(S,p4,rising_northeast(O)) :- lin_sign(S,O,1,1,1).
vocabulary(p4,rising_northwest,1,"moving up and towards -x and +y").
holds(S,p4,rising_northwest(O)) :- lin_sign(S,O,-1,1,1).
vocabulary(p4,rising_southeast,1,"moving up and towards +x and -y").
holds(S,p4,rising_southeast(O)) :- lin_sign(S,O,1,-1,1).
vocabulary(p4,rising_southwest,1,"moving up and towards -x and -y").
holds(S,p4,rising_southwest(O)) :- lin_sign(S,O,-1,-1,1).
