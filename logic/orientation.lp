% =====================================================================
% orientation.lp -- aspect P3: orientation of object1.
%
% Input: has_face/2 and radius_spread/2 (schema.lp), and a full-form
% state (state/1 with face_angle/4 of schema.lp, tilt_pose/4 and
% origin_xy/4 of state_input.lp) or a compact one (measured/23, read
% directly: its six axis angles, tilt and tilt heading).
%
% Orientation is read from object1's own frame: which local axis points
% up, and how far the top axis tilts.  The axes that count are the
% orientation axes (orientation_axis/2):
%   - an object with flat faces (has_face/2: a box, a cylinder's ends, a
%     mesh's flat base) counts the axes of its faces and their opposites
%     (the axis through a flat base also tells when the object stands on
%     it); a face counts as up within upright_tol;
%   - a free-form object (no flat face along an axis, and not round: a
%     rock, a figure) counts all six local axes, the nearest to +z being
%     up within free_form_tol, so every rest near a pose reads the same;
%   - a round object (hull vertex distances from the hull's centroid
%     within round_tol permille: a sphere) and an object without radius_spread/2
%     and faces has none: orientation_free.
%
% Decision list, per state:
%   1. no orientation axis                       -> orientation_free
%   2. an axis is up (the nearest to +z, within the tolerance) -> that
%      axis decides: top straight_along_z, bottom upside_down, front
%      front_up, back back_up, left left_up, right right_up
%   3. tilt <= free_form_tol                     -> straight_along_z (the
%      top axis points up though it is no orientation axis: an object
%      whose only flat faces are on its sides, standing; like a free-form
%      object it rests on a curved end anywhere up to tens of degrees off)
%   3b. |tilt - half_pi| <= side_tol             -> lying_on_side
%   4. tilt < half_pi                            -> tilted_east/north/
%      west/south by the quadrant of tilt_heading (the direction the
%      local +z axis leans towards)
%   5. otherwise (tilt > half_pi)                 -> tilted_inverted
%
% Two local axes are pi/2 or pi apart, so with tolerances below pi/4 at
% most one axis can be up; for larger ones the up axis is the one with the
% smallest angle, ties broken by the order top, bottom, front, back,
% left, right, so exactly one holds(S,p3,_) per state whatever the
% constants.  A box keeps the predicates of a face-by-face reading: its
% faces are its axes.
% =====================================================================

%*! upright_tol
Angle (mrad) within which an orientation axis of an object with flat
faces counts as pointing up (+z).  Default 280 (16 degrees): the tilt of
a release at the corners of the paper's roll, pitch band (pi/16 each) is
277 mrad, so every such release of an upright object reads upright.
*%
#const upright_tol = 280.

%*! free_form_tol
Angle (mrad) within which the nearest local axis of a free-form object
(no flat face) counts as pointing up.  Default 785 (pi/4): such an object
rests on whatever facet lies under it, anywhere up to tens of degrees
off, and the nearest axis is the reading that stays the same.
*%
#const free_form_tol = 785.

%*! round_tol
Spread (permille of the largest) of the distances of object1's hull
vertices from the hull's centroid within which object1 counts as round.
Default 20.
*%
#const round_tol = 20.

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

%*! axis_pad_angle
Added (mrad) to the angle of a local axis that is not an orientation
axis, so that it can neither be up nor beat another (4000 > pi).
*%
#const axis_pad_angle = 4000.

% optional input: a sphere has no has_face/2 fact
#defined has_face/2.
#defined face_angle/4.
#defined radius_spread/2.

%*! face_rank(F,K)
Local axis F of object1 (named by its face) and its tie-break rank K.
*%
face_rank(top,1). face_rank(bottom,2). face_rank(front,3).
face_rank(back,4). face_rank(left,5). face_rank(right,6).

%*! opposite(F,G)
Local axes F and G point in opposite directions.
*%
opposite(top,bottom). opposite(front,back). opposite(left,right).
opposite(G,F) :- opposite(F,G).

%*! flat_faced(O1)
Object1 has at least one flat face along a local axis.
*%
flat_faced(O1) :- object1(O1), has_face(O1,F), face_rank(F,_).

%*! round(O1)
Object1 is round: its hull vertices lie within round_tol permille of
one distance from the hull's centroid.
*%
round(O1) :- radius_spread(O1,P), P <= round_tol.

%*! free_form(O1)
Object1 has no flat face and is not round: its frame alone tells its
orientation.
*%
free_form(O1) :- radius_spread(O1,_), not flat_faced(O1), not round(O1).

%*! orientation_axis(O1,F)
Local axis F counts for the orientation of object1.
*%
orientation_axis(O1,F) :- has_face(O1,F), face_rank(F,_).
orientation_axis(O1,F) :- has_face(O1,G), opposite(G,F).
orientation_axis(O1,F) :- free_form(O1), face_rank(F,_).

%*! faced(O1)
Object1 has at least one orientation axis.
*%
faced(O1) :- orientation_axis(O1,_).

%*! axis_tol(O1,T)
An orientation axis of object1 is up when within T mrad of +z.
*%
axis_tol(O1,upright_tol) :- flat_faced(O1).
axis_tol(O1,free_form_tol) :- free_form(O1).

%*! axis_pad(O1,F,M)
Pad M (mrad) added to the angle of local axis F: 0 for an orientation
axis, axis_pad_angle for another.
*%
axis_pad(O1,F,0) :- orientation_axis(O1,F).
axis_pad(O1,F,axis_pad_angle) :- object1(O1), face_rank(F,_),
    not orientation_axis(O1,F).

%*! axis_pads(O1,M1,M2,M3,M4,M5,M6)
The six pads of object1 in rank order (for the compact form).
*%
axis_pads(O1,M1,M2,M3,M4,M5,M6) :- faced(O1), axis_pad(O1,top,M1),
    axis_pad(O1,bottom,M2), axis_pad(O1,front,M3), axis_pad(O1,back,M4),
    axis_pad(O1,left,M5), axis_pad(O1,right,M6).


%*! up_candidate(S,O1,F,A,K)
Orientation axis F (rank K) of object1 has angle A within its tolerance
of +z in state S (full form).
*%
up_candidate(S,O1,F,A,K) :- state(S), orientation_axis(O1,F), axis_tol(O1,T),
    face_rank(F,K), face_angle(S,O1,F,A), A <= T.

%*! beaten(S,O1,F)
Another up candidate is closer to +z than axis F (or as close, with a
lower rank).
*%
beaten(S,O1,F) :- up_candidate(S,O1,F,A,_), up_candidate(S,O1,_,A2,_),
    A2 < A.
beaten(S,O1,F) :- up_candidate(S,O1,F,A,K), up_candidate(S,O1,_,A,K2),
    K2 < K.

%*! up_face(S,O1,F)
Axis F of object1 is the axis pointing up in state S (at most one).  In
the compact form the six angles A1..A6 come in rank order, each with its
pad M1..M6, so axis K is up when A_K+M_K is within the tolerance and no
other axis beats it: A_J+M_J > A_K+M_K for the lower ranks J < K and
A_J+M_J >= A_K+M_K for the higher ones.
*%
up_face(S,O1,F) :- up_candidate(S,O1,F,_,_), not beaten(S,O1,F).
up_face(S,O1,top) :-
    measured(S,Q1,Q2,Q3,Q4,Q5,Q6,A1,A2,A3,A4,A5,A6,Q13,Q14,Q15,Q16,Q17,Q18,Q19,Q20,Q21,Q22),
    axis_pads(O1,M1,M2,M3,M4,M5,M6), axis_tol(O1,T), B1 = A1+M1, B1 <= T,
    A2+M2 >= B1, A3+M3 >= B1, A4+M4 >= B1, A5+M5 >= B1, A6+M6 >= B1.
up_face(S,O1,bottom) :-
    measured(S,Q1,Q2,Q3,Q4,Q5,Q6,A1,A2,A3,A4,A5,A6,Q13,Q14,Q15,Q16,Q17,Q18,Q19,Q20,Q21,Q22),
    axis_pads(O1,M1,M2,M3,M4,M5,M6), axis_tol(O1,T), B2 = A2+M2, B2 <= T,
    A1+M1 > B2, A3+M3 >= B2, A4+M4 >= B2, A5+M5 >= B2, A6+M6 >= B2.
up_face(S,O1,front) :-
    measured(S,Q1,Q2,Q3,Q4,Q5,Q6,A1,A2,A3,A4,A5,A6,Q13,Q14,Q15,Q16,Q17,Q18,Q19,Q20,Q21,Q22),
    axis_pads(O1,M1,M2,M3,M4,M5,M6), axis_tol(O1,T), B3 = A3+M3, B3 <= T,
    A1+M1 > B3, A2+M2 > B3, A4+M4 >= B3, A5+M5 >= B3, A6+M6 >= B3.
up_face(S,O1,back) :-
    measured(S,Q1,Q2,Q3,Q4,Q5,Q6,A1,A2,A3,A4,A5,A6,Q13,Q14,Q15,Q16,Q17,Q18,Q19,Q20,Q21,Q22),
    axis_pads(O1,M1,M2,M3,M4,M5,M6), axis_tol(O1,T), B4 = A4+M4, B4 <= T,
    A1+M1 > B4, A2+M2 > B4, A3+M3 > B4, A5+M5 >= B4, A6+M6 >= B4.
up_face(S,O1,left) :-
    measured(S,Q1,Q2,Q3,Q4,Q5,Q6,A1,A2,A3,A4,A5,A6,Q13,Q14,Q15,Q16,Q17,Q18,Q19,Q20,Q21,Q22),
    axis_pads(O1,M1,M2,M3,M4,M5,M6), axis_tol(O1,T), B5 = A5+M5, B5 <= T,
    A1+M1 > B5, A2+M2 > B5, A3+M3 > B5, A4+M4 > B5, A6+M6 >= B5.
up_face(S,O1,right) :-
    measured(S,Q1,Q2,Q3,Q4,Q5,Q6,A1,A2,A3,A4,A5,A6,Q13,Q14,Q15,Q16,Q17,Q18,Q19,Q20,Q21,Q22),
    axis_pads(O1,M1,M2,M3,M4,M5,M6), axis_tol(O1,T), B6 = A6+M6, B6 <= T,
    A1+M1 > B6, A2+M2 > B6, A3+M3 > B6, A4+M4 > B6, A5+M5 > B6.

%*! some_face_up(S,O1)
Some axis of object1 points up in state S (full form).
*%
some_face_up(S,O1) :- up_face(S,O1,_), state(S).

%*! no_face_up(S,O1,T,H)
Object1 has orientation axes, none up in state S; its tilt is T, tilt
heading H.
*%
no_face_up(S,O1,T,H) :- state(S), faced(O1), tilt_pose(S,O1,T,H),
    not some_face_up(S,O1).
no_face_up(S,O1,T,H) :- object1(O1),
    measured(S,Q1,Q2,Q3,Q4,T,H,A1,A2,A3,A4,A5,A6,Q13,Q14,Q15,Q16,Q17,Q18,Q19,Q20,Q21,Q22),
    axis_pads(O1,M1,M2,M3,M4,M5,M6), axis_tol(O1,Tol),
    A1+M1 > Tol, A2+M2 > Tol, A3+M3 > Tol,
    A4+M4 > Tol, A5+M5 > Tol, A6+M6 > Tol.

%*! top_up(S,O1)
No orientation axis of object1 is up in state S, but its top axis is
within free_form_tol of +z, and the top axis is no orientation axis
(object1's flat faces are all on its sides, so its top is curved and it
rests as a free-form object does); and it does not lie on a side (with
odd constants both could hold).
*%
top_up(S,O1) :- no_face_up(S,O1,T,_), T <= free_form_tol, not lying(S,O1),
    not orientation_axis(O1,top).

%*! lying(S,O1)
Object1 (no axis up) lies on a side: tilt within side_tol of pi/2.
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
vocabulary(p3,orientation_free,1,"object1 has no orientation axis (round, a sphere): any pose is the same orientation").
holds(S,p3,orientation_free(O1)) :- origin_xy(S,O1,_,_), not faced(O1).
holds(S,p3,orientation_free(O1)) :- object1(O1),
    measured(S,Q1,Q2,Q3,Q4,Q5,Q6,Q7,Q8,Q9,Q10,Q11,Q12,Q13,Q14,Q15,Q16,Q17,Q18,Q19,Q20,Q21,Q22),
    not faced(O1).
vocabulary(p3,straight_along_z,1,"object1 stands straight along z: its top axis (+z) points up").
holds(S,p3,straight_along_z(O1)) :- up_face(S,O1,top).
holds(S,p3,straight_along_z(O1)) :- top_up(S,O1).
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
holds(S,p3,tilted_east(O1)) :- no_face_up(S,O1,T,H), not lying(S,O1), not top_up(S,O1),
    T < half_pi, H > -quarter_pi, H <= quarter_pi.
vocabulary(p3,tilted_north,1,"tilted, top axis leaning north (heading in (pi/4, 3pi/4])").
holds(S,p3,tilted_north(O1)) :- no_face_up(S,O1,T,H), not lying(S,O1), not top_up(S,O1),
    T < half_pi, H > quarter_pi, H <= three_quarter_pi.
vocabulary(p3,tilted_west,1,"tilted, top axis leaning west (heading beyond 3pi/4 or at most -3pi/4)").
holds(S,p3,tilted_west(O1)) :- no_face_up(S,O1,T,H), not lying(S,O1), not top_up(S,O1),
    T < half_pi, H > three_quarter_pi.
holds(S,p3,tilted_west(O1)) :- no_face_up(S,O1,T,H), not lying(S,O1), not top_up(S,O1),
    T < half_pi, H <= -three_quarter_pi.
vocabulary(p3,tilted_south,1,"tilted, top axis leaning south (heading in (-3pi/4, -pi/4])").
holds(S,p3,tilted_south(O1)) :- no_face_up(S,O1,T,H), not lying(S,O1), not top_up(S,O1),
    T < half_pi, H > -three_quarter_pi, H <= -quarter_pi.
vocabulary(p3,tilted_inverted,1,"no face up, top axis pointing below the horizon but not lying on a side").
holds(S,p3,tilted_inverted(O1)) :- no_face_up(S,O1,T,_), not lying(S,O1), not top_up(S,O1),
    T >= half_pi.
