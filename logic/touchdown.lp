% =====================================================================
% touchdown.lp -- where a release comes down: the touchdown features of
% the safe default (included by allowed.lp; reads allowed.lp's value/6
% and candidate/4, safe_boxes.lp's input facts).
%
% Input fact written by `qsrsim fit` when the box model uses them:
%   safe_touchdown(A,O1,O2,H,G).   object2's surface height H (mm) and the
%                                  gravity G (mm/s^2, > 0)
%   safe_feature_limit(A,O1,O2,F,Lo,Hi).  the range of feature F (td_x,
%                                  td_y, td_margin, td_clear) over the
%                                  step-2 limits
%   safe_outline_edge(A,O1,O2,E,EA,EB,EC).  edge E of the convex outline of
%                                  object2's surface: inward unit normal
%                                  (EA,EB) times 1000, EC = EA x0 + EB y0
%                                  (mm) at a point of the edge
%   safe_outline_centre(A,O1,O2,X,Y).  the outline's centroid (mm), which
%                                  repair.lp moves touchdown points towards
%   safe_clutter_edge(A,O1,O2,C,E,EA,EB,EC).  edge E of the footprint (the
%                                  convex hull of its xy projection) of
%                                  clutter body C, in the convention of
%                                  safe_outline_edge/7 (inward normal)
% For a candidate inside the step-2 limits (so every term fits 32 bits, as
% `qsrsim fit` checks), with dz = z - H and D = vz^2 + 2 G dz:
%   T  = 1000 (vz + isqrt(D)) / G    ms of free flight down to height H
%                                    (0 when the release is not above H)
%   td_x = x + vx T / 1000,  td_y = y + vy T / 1000     (mm)
%   td_margin = min over the edges of (EA td_x + EB td_y - EC) / 1000
%               (mm inside the outline, negative outside; only with edges)
%   td_clear = min over the clutter bodies C of
%              max over C's edges of (EC - EA td_x - EB td_y) / 1000
%               (mm outside the nearest footprint: per body the farthest
%               edge line the point lies beyond; negative inside one;
%               only with clutter edges)
% Divisions truncate toward zero, as in qsrsim.learn.safe.touchdown and
% touchdown_margin, touchdown_clearance.
% =====================================================================

#defined safe_touchdown/5.
#defined safe_feature_limit/6.
#defined safe_outline_edge/7.
#defined safe_clutter_edge/8.

% The number of Newton steps is the constant td_sqrt_steps of allowed.lp (a file
% that others include defines no constant: loading logic/*.lp together
% would define it twice).

%*! td_outside_limits(K,A,O1,O2)
Candidate K has a parameter outside the step-2 limits: no touchdown is
computed for it (its terms could overflow; no box holds it anyway).
*%
td_outside_limits(K,A,O1,O2) :- outside_limits(K,A,O1,O2,_).

%*! td_fall(K,A,O1,O2,D)
Candidate K is released above height H; D = vz^2 + 2 G (z - H) > 0.
*%
td_fall(K,A,O1,O2,VZ*VZ + 2*G*(Z-H)) :-
    safe_touchdown(A,O1,O2,H,G), candidate(K,A,O1,O2),
    not td_outside_limits(K,A,O1,O2),
    value(K,A,O1,O2,z,Z), value(K,A,O1,O2,vz,VZ), Z > H.

%*! isqrt_wanted(D)
Some rule needs the integer square root of D (0 < D < 2^31): a candidate's
fall here, a repair region's in repair.lp.
*%
isqrt_wanted(D) :- td_fall(_,_,_,_,D).

%*! isqrt_step(D,I,R)
Newton's iteration for isqrt(D): R after I steps from 46341 (above the
root of any D < 2^31); it decreases until it reaches isqrt(D).
*%
isqrt_step(D,0,46341) :- isqrt_wanted(D).
isqrt_step(D,I+1,R2) :- isqrt_step(D,I,R), I < td_sqrt_steps,
    R2 = (R + D/R) / 2, R2 < R.

%*! isqrt(D,R)
R = isqrt(D): the step where Newton's iteration stops decreasing.
*%
isqrt(D,R) :- isqrt_step(D,_,R), (R + D/R) / 2 >= R.

%*! td_time(K,A,O1,O2,T)
Milliseconds of free flight of candidate K down to height H.
*%
td_time(K,A,O1,O2,1000*(VZ+R)/G) :- td_fall(K,A,O1,O2,D), isqrt(D,R),
    safe_touchdown(A,O1,O2,_,G), value(K,A,O1,O2,vz,VZ).
td_time(K,A,O1,O2,0) :- safe_touchdown(A,O1,O2,H,_), candidate(K,A,O1,O2),
    not td_outside_limits(K,A,O1,O2), value(K,A,O1,O2,z,Z), Z <= H.

%*! td_point(K,A,O1,O2,X,Y)
Candidate K comes down through height H at X,Y (mm).
*%
td_point(K,A,O1,O2,X + VX*T/1000,Y + VY*T/1000) :- td_time(K,A,O1,O2,T),
    value(K,A,O1,O2,x,X), value(K,A,O1,O2,vx,VX),
    value(K,A,O1,O2,y,Y), value(K,A,O1,O2,vy,VY).

%*! td_edge_distance(K,A,O1,O2,E,D)
Candidate K's touchdown point lies D mm inside edge E of the outline
(negative: outside it).
*%
td_edge_distance(K,A,O1,O2,E,(EA*X + EB*Y - EC)/1000) :- td_point(K,A,O1,O2,X,Y),
    safe_outline_edge(A,O1,O2,E,EA,EB,EC).

%*! td_clutter_edge_distance(K,A,O1,O2,C,E,D)
Candidate K's touchdown point lies D mm beyond edge E of clutter body C's
footprint (negative: on its inner side).
*%
td_clutter_edge_distance(K,A,O1,O2,C,E,(EC - EA*X - EB*Y)/1000) :-
    td_point(K,A,O1,O2,X,Y), safe_clutter_edge(A,O1,O2,C,E,EA,EB,EC).

%*! td_clutter_clearance(K,A,O1,O2,C,D)
Candidate K's touchdown point lies D mm outside the footprint of clutter
body C: the largest distance beyond one of its edge lines (negative: inside
the footprint).
*%
td_clutter_clearance(K,A,O1,O2,C,D) :- td_point(K,A,O1,O2,_,_),
    safe_clutter_edge(A,O1,O2,C,_,_,_,_),
    D = #max{ V,E : td_clutter_edge_distance(K,A,O1,O2,C,E,V) }.

%*! feature_value(K,A,O1,O2,F,V)
The features the boxes bound: every parameter's value, and for a candidate
inside the limits its touchdown point td_x, td_y (mm), when the model has
the outline td_margin: how far inside its nearest edge (mm), and when it
has clutter footprints td_clear: how far outside the nearest one (mm).
*%
feature_value(K,A,O1,O2,P,V) :- value(K,A,O1,O2,P,V).
feature_value(K,A,O1,O2,td_x,X) :- td_point(K,A,O1,O2,X,_).
feature_value(K,A,O1,O2,td_y,Y) :- td_point(K,A,O1,O2,_,Y).
feature_value(K,A,O1,O2,td_margin,M) :- td_point(K,A,O1,O2,_,_),
    safe_outline_edge(A,O1,O2,_,_,_,_), M = #min{ D,E : td_edge_distance(K,A,O1,O2,E,D) }.
feature_value(K,A,O1,O2,td_clear,M) :- td_point(K,A,O1,O2,_,_),
    safe_clutter_edge(A,O1,O2,_,_,_,_,_),
    M = #min{ D,C : td_clutter_clearance(K,A,O1,O2,C,D) }.
