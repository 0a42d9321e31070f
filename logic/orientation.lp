% =====================================================================
% orientation.lp -- aspect P3: orientation of object1.
%
% Input: has_face/2, and state/1 with face_angle/4 (schema.lp) or
% face_angles/8 (state_input.lp); tilt_pose/4 and origin_xy/4 of
% state_input.lp.
%
% Decision list, per state:
%   1. object1 has no named face (no has_face/2 with top, bottom, front,
%      back, left or right: a sphere)            -> orientation_free
%   2. a face is up (face_angle <= upright_tol)   -> that face decides:
%      top straight_along_z, bottom upside_down, front front_up,
%      back back_up, left left_up, right right_up
%   3. |tilt - half_pi| <= side_tol              -> lying_on_side
%   4. tilt < half_pi                            -> tilted_east/north/
%      west/south by the quadrant of tilt_heading (the direction the
%      local +z axis leans towards)
%   5. otherwise (tilt > half_pi)                 -> tilted_inverted
%
% With upright_tol < 785 (pi/4) at most one face can be up, since the
% normals of two faces of a box are pi/2 or pi apart.  For larger
% overrides the up face is the one with the smallest angle, ties broken
% by the order top, bottom, front, back, left, right, so exactly one
% holds(S,p3,_) per state whatever the constants.
% =====================================================================

%*! upright_tol
Angle (mrad) within which a face normal counts as pointing up (+z).
Default 262 (about 15 degrees).
*%
#const upright_tol = 262.

%*! side_tol
Angle (mrad) within which a tilt of pi/2 counts as lying on a side.
Default 262.
*%
#const side_tol = 262.

%*! half_pi
pi/2 in mrad (1571).
*%
#const half_pi = 1571.

%*! quarter_pi
pi/4 in mrad (785): half width of a heading quadrant.
*%
#const quarter_pi = 785.

%*! three_quarter_pi
3*pi/4 in mrad (2356).
*%
#const three_quarter_pi = 2356.

% optional input: a sphere has no has_face/2 fact
#defined has_face/2.
#defined face_angle/4.

%*! face_rank(F,K)
Named face F of object1 and its tie-break rank K.
*%
face_rank(top,1). face_rank(bottom,2). face_rank(front,3).
face_rank(back,4). face_rank(left,5). face_rank(right,6).

%*! faced(O1)
Object1 has at least one named face.
*%
faced(O1) :- object1(O1), has_face(O1,F), face_rank(F,_).

%*! up_candidate(S,O1,F,A,K)
Face F (rank K) of object1 has angle A <= upright_tol to +z in state S
(full form).
*%
up_candidate(S,O1,F,A,K) :- state(S), faced(O1), has_face(O1,F),
    face_rank(F,K), face_angle(S,O1,F,A), A <= upright_tol.

%*! beaten(S,O1,F)
Another up candidate is closer to +z than face F (or as close, with a
lower rank).
*%
beaten(S,O1,F) :- up_candidate(S,O1,F,A,_), up_candidate(S,O1,_,A2,_),
    A2 < A.
beaten(S,O1,F) :- up_candidate(S,O1,F,A,K), up_candidate(S,O1,_,A,K2),
    K2 < K.

%*! up_face(S,O1,F)
Face F of object1 is the face pointing up in state S (at most one).  In
the compact form the six angles A1..A6 come in rank order (#sup for a
face object1 does not have), so face K is up when A_K <= upright_tol and
no other face beats it: A_J > A_K for the lower ranks J < K and
A_J >= A_K for the higher ones.
*%
up_face(S,O1,F) :- up_candidate(S,O1,F,_,_), not beaten(S,O1,F).
up_face(final(I),O1,top) :-
    face_angles(final(I),O1,A1,A2,A3,A4,A5,A6),
    A1 <= upright_tol,
    A2 >= A1, A3 >= A1, A4 >= A1, A5 >= A1, A6 >= A1.
up_face(final(I),O1,bottom) :-
    face_angles(final(I),O1,A1,A2,A3,A4,A5,A6),
    A2 <= upright_tol,
    A1 > A2, A3 >= A2, A4 >= A2, A5 >= A2, A6 >= A2.
up_face(final(I),O1,front) :-
    face_angles(final(I),O1,A1,A2,A3,A4,A5,A6),
    A3 <= upright_tol,
    A1 > A3, A2 > A3, A4 >= A3, A5 >= A3, A6 >= A3.
up_face(final(I),O1,back) :-
    face_angles(final(I),O1,A1,A2,A3,A4,A5,A6),
    A4 <= upright_tol,
    A1 > A4, A2 > A4, A3 > A4, A5 >= A4, A6 >= A4.
up_face(final(I),O1,left) :-
    face_angles(final(I),O1,A1,A2,A3,A4,A5,A6),
    A5 <= upright_tol,
    A1 > A5, A2 > A5, A3 > A5, A4 > A5, A6 >= A5.
up_face(final(I),O1,right) :-
    face_angles(final(I),O1,A1,A2,A3,A4,A5,A6),
    A6 <= upright_tol,
    A1 > A6, A2 > A6, A3 > A6, A4 > A6, A5 > A6.

%*! some_face_up(S,O1)
Some face of object1 points up in state S (full form).
*%
some_face_up(S,O1) :- up_face(S,O1,_), state(S).

%*! no_face_up(S,O1,T,H)
Object1 has faces, none up in state S; its tilt is T, tilt heading H.
*%
no_face_up(S,O1,T,H) :- state(S), faced(O1), tilt_pose(S,O1,T,H),
    not some_face_up(S,O1).
no_face_up(final(I),O1,T,H) :- tilt_pose(final(I),O1,T,H),
    face_angles(final(I),O1,A1,A2,A3,A4,A5,A6),
    A1 > upright_tol, A2 > upright_tol, A3 > upright_tol,
    A4 > upright_tol, A5 > upright_tol, A6 > upright_tol, faced(O1).

%*! lying(S,O1)
Object1 (no face up) lies on a side: tilt within side_tol of pi/2.
*%
lying(S,O1) :- no_face_up(S,O1,T,_), T >= half_pi - side_tol,
    T <= half_pi + side_tol.

%*! holds(S,p3,P)
P is the orientation predicate of state S (exactly one per state).
*%
%*! vocabulary(Aspect,Name,Arity,Meaning)
Predicate Name/Arity of aspect Aspect belongs to the description
vocabulary; Meaning says what it means (listed by qsrsim vocabulary).
*%
vocabulary(p3,orientation_free,1,"object1 has no distinguished face (a sphere): any pose is the same orientation").
holds(S,p3,orientation_free(O1)) :- origin_xy(S,O1,_,_), not faced(O1).
vocabulary(p3,straight_along_z,1,"object1 stands straight along z: its top face points up").
holds(S,p3,straight_along_z(O1)) :- up_face(S,O1,top).
vocabulary(p3,upside_down,1,"object1 is upside down: its bottom face points up").
holds(S,p3,upside_down(O1)) :- up_face(S,O1,bottom).
vocabulary(p3,front_up,1,"object1 lies with its front face (+x) up").
holds(S,p3,front_up(O1)) :- up_face(S,O1,front).
vocabulary(p3,back_up,1,"object1 lies with its back face (-x) up").
holds(S,p3,back_up(O1)) :- up_face(S,O1,back).
vocabulary(p3,left_up,1,"object1 lies with its left face (+y) up").
holds(S,p3,left_up(O1)) :- up_face(S,O1,left).
vocabulary(p3,right_up,1,"object1 lies with its right face (-y) up").
holds(S,p3,right_up(O1)) :- up_face(S,O1,right).
vocabulary(p3,lying_on_side,1,"no face up and the top axis about horizontal (tilt within side_tol of pi/2)").
holds(S,p3,lying_on_side(O1)) :- lying(S,O1).
vocabulary(p3,tilted_east,1,"tilted, top axis leaning east (heading in (-pi/4, pi/4])").
holds(S,p3,tilted_east(O1)) :- no_face_up(S,O1,T,H), not lying(S,O1),
    T < half_pi, H > -quarter_pi, H <= quarter_pi.
vocabulary(p3,tilted_north,1,"tilted, top axis leaning north (heading in (pi/4, 3pi/4])").
holds(S,p3,tilted_north(O1)) :- no_face_up(S,O1,T,H), not lying(S,O1),
    T < half_pi, H > quarter_pi, H <= three_quarter_pi.
vocabulary(p3,tilted_west,1,"tilted, top axis leaning west (heading beyond 3pi/4 or at most -3pi/4)").
holds(S,p3,tilted_west(O1)) :- no_face_up(S,O1,T,H), not lying(S,O1),
    T < half_pi, H > three_quarter_pi.
holds(S,p3,tilted_west(O1)) :- no_face_up(S,O1,T,H), not lying(S,O1),
    T < half_pi, H <= -three_quarter_pi.
vocabulary(p3,tilted_south,1,"tilted, top axis leaning south (heading in (-3pi/4, -pi/4])").
holds(S,p3,tilted_south(O1)) :- no_face_up(S,O1,T,H), not lying(S,O1),
    T < half_pi, H > -three_quarter_pi, H <= -quarter_pi.
vocabulary(p3,tilted_inverted,1,"no face up, top axis pointing below the horizon but not lying on a side").
holds(S,p3,tilted_inverted(O1)) :- no_face_up(S,O1,T,_), not lying(S,O1),
    T >= half_pi.
