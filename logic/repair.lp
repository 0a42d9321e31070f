% =====================================================================
% repair.lp -- the nearest allowed release state, by optimisation.
%
% Add it to an allowed.lp query when a refused state should get a repair.
% Usage:  python -m clingo logic/allowed.lp logic/repair.lp RESULTS.lp candidate.lp --quiet=1
% (--quiet=1 prints only the last model, the optimal one.)
%
% For the given release_state/5 that allowed.lp refuses, one target region
% is chosen: a safe box (mode safe) or SValLim (mode paper, Condition 2).
% Each parameter moves to the nearest value inside the region shrunk by a
% margin on each side (repair_margin_permille of the region's width), and
% the sum over the parameters of |change| scaled by the step-2 range is
% minimised.  Values outside the limits are first clamped to them, so the
% scaled cost of a parameter never exceeds repair_scale (+ its range) and
% the #minimize sum stays far inside 32-bit integers.
% A region that bounds the touchdown margin (td_margin, touchdown.lp) may
% move x and y further: the touchdown point goes straight towards the
% centre of object2's outline (safe_outline_centre/5) until it lies far
% enough inside every edge (the margin is concave, so it only grows on
% that way).
% A region that narrows the clearance from the clutter (td_clear,
% touchdown.lp) below its whole range is not a repair target: no move here
% is known to keep the touchdown point far enough from every clutter
% footprint, and a repair the model then refused would be wrong.  A region
% whose td_clear bounds are the feature's whole range (safe_feature_limit/6)
% constrains nothing (every state inside the limits meets them) and stays
% a target.
% =====================================================================

#defined safe_limit/6.
#defined safe_touchdown/5.
#defined safe_outline_edge/7.
#defined safe_outline_centre/5.
#defined safe_feature_limit/6.

%*! #const repair_margin_permille=100.
Margin kept inside the target region, per side, in permille of its width
(0 .. 450).
*%
#const repair_margin_permille = 100.
%*! #const repair_scale=10000.
Cost of moving a parameter across its whole step-2 range.
*%
#const repair_scale = 10000.

%*! repair_range(A,O1,O2,P,Lo,Hi)
The range that scales changes of P: the step-2 limits (safe_limit/6),
else the span of P's bins.
*%
repair_range(A,O1,O2,P,Lo,Hi) :- safe_limit(A,O1,O2,P,Lo,Hi).
repair_range(A,O1,O2,P,Lo,Hi) :- nbins(A,O1,O2,P,NB), not safe_limit(A,O1,O2,P,_,_),
    bin(A,O1,O2,P,1,Lo,_,_), bin(A,O1,O2,P,NB,_,Hi,_).

%*! repair_weight(A,O1,O2,P,W)
Cost per unit change of P: repair_scale / width of its range (at least 1).
*%
repair_weight(A,O1,O2,P,repair_scale / (Hi-Lo)) :- repair_range(A,O1,O2,P,Lo,Hi),
    Hi-Lo > 0, Hi-Lo <= repair_scale.
repair_weight(A,O1,O2,P,1) :- repair_range(A,O1,O2,P,Lo,Hi), Hi-Lo > repair_scale.
repair_weight(A,O1,O2,P,repair_scale) :- repair_range(A,O1,O2,P,Lo,Lo).

%*! repair_from(A,O1,O2,P,V)
The refused given value of P, clamped into its range.
*%
repair_from(A,O1,O2,P,Lo) :- refused(A,O1,O2), value(given,A,O1,O2,P,V),
    repair_range(A,O1,O2,P,Lo,_), V < Lo.
repair_from(A,O1,O2,P,Hi) :- refused(A,O1,O2), value(given,A,O1,O2,P,V),
    repair_range(A,O1,O2,P,_,Hi), V > Hi.
repair_from(A,O1,O2,P,V) :- refused(A,O1,O2), value(given,A,O1,O2,P,V),
    repair_range(A,O1,O2,P,Lo,Hi), Lo <= V, V <= Hi.

%*! repair_region(A,O1,O2,R)
R is a region whose states are allowed: box(B) for a safe box B in mode
safe, svallim in mode paper.
*%
repair_region(A,O1,O2,box(B)) :- refused(A,O1,O2), safe_box(A,O1,O2,B),
                                 allowed_mode = safe.
repair_region(A,O1,O2,svallim) :- refused(A,O1,O2), nbins_model(A,O1,O2),
                                  allowed_mode = paper.

%*! region_bound(A,O1,O2,R,P,Lo,Hi)
Region R bounds P to Lo..Hi.
*%
region_bound(A,O1,O2,box(B),P,Lo,Hi) :- repair_region(A,O1,O2,box(B)),
                                        box(A,O1,O2,B,P,Lo,Hi).
region_bound(A,O1,O2,svallim,P,Lo,Hi) :- repair_region(A,O1,O2,svallim),
                                         svallim(A,O1,O2,P,Lo,Hi).

%*! region_inner(A,O1,O2,R,P,Lo,Hi)
Region R shrunk by the margin on both sides.
*%
region_inner(A,O1,O2,R,P,Lo+M,Hi-M) :- region_bound(A,O1,O2,R,P,Lo,Hi),
    M = (Hi-Lo) * repair_margin_permille / 1000.

%*! repair_projection(A,O1,O2,R,P,T)
The nearest value to the (clamped) given value of P inside region R, each
parameter on its own.
*%
repair_projection(A,O1,O2,R,P,Lo) :- region_inner(A,O1,O2,R,P,Lo,_),
    repair_from(A,O1,O2,P,V), V < Lo.
repair_projection(A,O1,O2,R,P,Hi) :- region_inner(A,O1,O2,R,P,Lo,Hi),
    repair_from(A,O1,O2,P,V), V > Hi, V >= Lo.
repair_projection(A,O1,O2,R,P,V) :- region_inner(A,O1,O2,R,P,Lo,Hi),
    repair_from(A,O1,O2,P,V), Lo <= V, V <= Hi.

% ---------------------------------------------------------------------
% Touchdown bounds (touchdown.lp): a box may also bound where the release
% comes down, td = (x, y) + (vx, vy) T / 1000.  The other parameters are
% projected first; the fall time T then follows from the projected z and
% vz, and x (y) moves to the nearest value that keeps both x and td_x
% (y and td_y) inside the region.  A region where no such x (y) exists is
% not a repair target.
% ---------------------------------------------------------------------

%*! touchdown_pair(P,F)
Parameter P is moved to bring touchdown feature F into a region.
*%
touchdown_pair(x,td_x). touchdown_pair(y,td_y).

%*! touchdown_velocity(P,V)
V is the velocity that carries parameter P during the fall.
*%
touchdown_velocity(x,vx). touchdown_velocity(y,vy).

%*! region_fall(A,O1,O2,R,D)
Region R bounds a touchdown feature and its projected release lies above
the surface: D = vz^2 + 2 G (z - H) for the projected z, vz.
*%
region_fall(A,O1,O2,R,VZ*VZ + 2*G*(Z-H)) :- region_inner(A,O1,O2,R,td_x,_,_),
    safe_touchdown(A,O1,O2,H,G), repair_projection(A,O1,O2,R,z,Z),
    repair_projection(A,O1,O2,R,vz,VZ), Z > H.

%*! isqrt_wanted(D)
touchdown.lp's request for isqrt(D): here, a repair region's fall.
*%
isqrt_wanted(D) :- region_fall(_,_,_,_,D).

%*! region_time(A,O1,O2,R,T)
Milliseconds of free flight of region R's projected release (the square
root from touchdown.lp's isqrt/2).
*%
region_time(A,O1,O2,R,1000*(VZ+Q)/G) :- region_fall(A,O1,O2,R,D), isqrt(D,Q),
    safe_touchdown(A,O1,O2,_,G), repair_projection(A,O1,O2,R,vz,VZ).
region_time(A,O1,O2,R,0) :- region_inner(A,O1,O2,R,td_x,_,_),
    safe_touchdown(A,O1,O2,H,_), repair_projection(A,O1,O2,R,z,Z), Z <= H.

%*! touchdown_offset(A,O1,O2,R,P,O)
In region R, the fall carries P by O (mm): td = P + O.
*%
touchdown_offset(A,O1,O2,R,P,VP*T/1000) :- region_time(A,O1,O2,R,T),
    touchdown_velocity(P,PV), repair_projection(A,O1,O2,R,PV,VP).

%*! touchdown_low(A,O1,O2,R,P,L)
The lower end of P's window in region R: the larger of P's own bound and
the one its touchdown bound implies.
*%
touchdown_low(A,O1,O2,R,P,PL) :- touchdown_offset(A,O1,O2,R,P,O), touchdown_pair(P,F),
    region_inner(A,O1,O2,R,P,PL,_), region_inner(A,O1,O2,R,F,FL,_), PL >= FL-O.
touchdown_low(A,O1,O2,R,P,FL-O) :- touchdown_offset(A,O1,O2,R,P,O), touchdown_pair(P,F),
    region_inner(A,O1,O2,R,P,PL,_), region_inner(A,O1,O2,R,F,FL,_), PL < FL-O.
%*! touchdown_high(A,O1,O2,R,P,U)
The upper end of P's window in region R (the smaller of the two bounds).
*%
touchdown_high(A,O1,O2,R,P,PU) :- touchdown_offset(A,O1,O2,R,P,O), touchdown_pair(P,F),
    region_inner(A,O1,O2,R,P,_,PU), region_inner(A,O1,O2,R,F,_,FU), PU <= FU-O.
touchdown_high(A,O1,O2,R,P,FU-O) :- touchdown_offset(A,O1,O2,R,P,O), touchdown_pair(P,F),
    region_inner(A,O1,O2,R,P,_,PU), region_inner(A,O1,O2,R,F,_,FU), PU > FU-O.
%*! touchdown_window(A,O1,O2,R,P,L,U)
In region R, P must lie in L..U: inside its own bounds, and so that the
touchdown feature paired with P lies inside its bounds (empty when L > U).
*%
touchdown_window(A,O1,O2,R,P,L,U) :- touchdown_low(A,O1,O2,R,P,L),
    touchdown_high(A,O1,O2,R,P,U).

%*! touchdown_moved(A,O1,O2,R,P)
In region R, P is moved by its touchdown window, not by its projection.
*%
touchdown_moved(A,O1,O2,R,P) :- touchdown_window(A,O1,O2,R,P,_,_).
%*! window_target(A,O1,O2,R,P,T)
In region R, P would move to T: its projection, or for x and y under
touchdown bounds the nearest value of their window.
*%
window_target(A,O1,O2,R,P,T) :- repair_projection(A,O1,O2,R,P,T),
    not touchdown_moved(A,O1,O2,R,P).
window_target(A,O1,O2,R,P,L) :- touchdown_window(A,O1,O2,R,P,L,U), L <= U,
    repair_from(A,O1,O2,P,V), V < L.
window_target(A,O1,O2,R,P,U) :- touchdown_window(A,O1,O2,R,P,L,U), L <= U,
    repair_from(A,O1,O2,P,V), V > U.
window_target(A,O1,O2,R,P,V) :- touchdown_window(A,O1,O2,R,P,L,U),
    repair_from(A,O1,O2,P,V), L <= V, V <= U.

%*! margin_region(A,O1,O2,R)
Region R bounds the touchdown margin (the model has object2's outline).
*%
margin_region(A,O1,O2,R) :- region_inner(A,O1,O2,R,td_margin,_,_).

%*! margin_start(A,O1,O2,R,X,Y)
In margin region R, the touchdown point X,Y of the window targets of x
and y.
*%
margin_start(A,O1,O2,R,TX+OX,TY+OY) :- margin_region(A,O1,O2,R),
    window_target(A,O1,O2,R,x,TX), window_target(A,O1,O2,R,y,TY),
    touchdown_offset(A,O1,O2,R,x,OX), touchdown_offset(A,O1,O2,R,y,OY).

%*! start_edge_distance(A,O1,O2,R,E,D)
Region R's start point lies D mm inside edge E (as touchdown.lp measures a
candidate's).
*%
start_edge_distance(A,O1,O2,R,E,(EA*X + EB*Y - EC)/1000) :-
    margin_start(A,O1,O2,R,X,Y), safe_outline_edge(A,O1,O2,E,EA,EB,EC).

%*! centre_edge_distance(A,O1,O2,E,D)
The outline's centre lies D mm inside edge E.
*%
centre_edge_distance(A,O1,O2,E,(EA*CX + EB*CY - EC)/1000) :-
    safe_outline_centre(A,O1,O2,CX,CY), safe_outline_edge(A,O1,O2,E,EA,EB,EC).

%*! short_edge(A,O1,O2,R,E,D,DC)
Region R's start point is not more than its lower margin bound L inside
edge E (D mm; the centre DC mm).
*%
short_edge(A,O1,O2,R,E,D,DC) :- start_edge_distance(A,O1,O2,R,E,D),
    region_inner(A,O1,O2,R,td_margin,L,_), D <= L, centre_edge_distance(A,O1,O2,E,DC).

%*! margin_stuck(A,O1,O2,R)
Even the centre is not far enough inside an edge region R needs.
*%
margin_stuck(A,O1,O2,R) :- short_edge(A,O1,O2,R,_,_,DC),
    region_inner(A,O1,O2,R,td_margin,L,_), DC <= L.

%*! edge_share(A,O1,O2,R,E,S)
Moving region R's start point S permille of the way to the centre brings
it L + 1 mm inside edge E (S rounded up).
*%
edge_share(A,O1,O2,R,E,(1000*(L+1-D) + DC-D-1) / (DC-D)) :-
    short_edge(A,O1,O2,R,E,D,DC), region_inner(A,O1,O2,R,td_margin,L,_), DC > L.

%*! margin_point(A,O1,O2,R,X,Y)
In margin region R, the touchdown point moved towards the centre by the
largest share an edge needs (not at all when none does).
*%
margin_point(A,O1,O2,R,X + S*(CX-X)/1000,Y + S*(CY-Y)/1000) :-
    margin_start(A,O1,O2,R,X,Y), not margin_stuck(A,O1,O2,R),
    safe_outline_centre(A,O1,O2,CX,CY),
    S = #max{ 0; V,E : edge_share(A,O1,O2,R,E,V) }, S <= 1000.

%*! point_edge_distance(A,O1,O2,R,E,D)
Region R's margin point lies D mm inside edge E.
*%
point_edge_distance(A,O1,O2,R,E,(EA*X + EB*Y - EC)/1000) :-
    margin_point(A,O1,O2,R,X,Y), safe_outline_edge(A,O1,O2,E,EA,EB,EC).

%*! margin_final(A,O1,O2,R,X,Y,M)
Region R's margin point X,Y and its margin M (mm inside the outline).
*%
margin_final(A,O1,O2,R,X,Y,M) :- margin_point(A,O1,O2,R,X,Y),
    M = #min{ D,E : point_edge_distance(A,O1,O2,R,E,D) }.

%*! repair_target(A,O1,O2,R,P,T)
In region R, P moves to T: its window target, except x and y in a margin
region, which follow the last margin point.
*%
repair_target(A,O1,O2,R,P,T) :- window_target(A,O1,O2,R,P,T), not margin_region(A,O1,O2,R).
repair_target(A,O1,O2,R,P,T) :- window_target(A,O1,O2,R,P,T), margin_region(A,O1,O2,R),
    P != x, P != y.
repair_target(A,O1,O2,R,x,X-OX) :- margin_final(A,O1,O2,R,X,_,_),
    touchdown_offset(A,O1,O2,R,x,OX).
repair_target(A,O1,O2,R,y,Y-OY) :- margin_final(A,O1,O2,R,_,Y,_),
    touchdown_offset(A,O1,O2,R,y,OY).

%*! repair_infeasible(A,O1,O2,R)
Region R cannot take the state: a parameter has no target in it (its
window, or the region shrunk by the margin, is empty; or the touchdown
time is unknown); or, in a margin region, the move towards the centre
ends outside the margin's bounds or outside x's or y's window; or R
narrows the clearance from the clutter (td_clear), which no move here
keeps.
*%
repair_infeasible(A,O1,O2,R) :- repair_region(A,O1,O2,R), repair_from(A,O1,O2,P,_),
    region_bound(A,O1,O2,R,P,_,_), not repair_target(A,O1,O2,R,P,_).
repair_infeasible(A,O1,O2,R) :- region_inner(A,O1,O2,R,td_x,_,_),
    not region_time(A,O1,O2,R,_).
repair_infeasible(A,O1,O2,R) :- margin_region(A,O1,O2,R),
    not margin_final(A,O1,O2,R,_,_,_).
repair_infeasible(A,O1,O2,R) :- margin_final(A,O1,O2,R,_,_,M),
    region_inner(A,O1,O2,R,td_margin,L,U), M < L.
repair_infeasible(A,O1,O2,R) :- margin_final(A,O1,O2,R,_,_,M),
    region_inner(A,O1,O2,R,td_margin,L,U), M > U.
repair_infeasible(A,O1,O2,R) :- repair_target(A,O1,O2,R,P,T), margin_region(A,O1,O2,R),
    touchdown_window(A,O1,O2,R,P,L,_), T < L.
repair_infeasible(A,O1,O2,R) :- repair_target(A,O1,O2,R,P,T), margin_region(A,O1,O2,R),
    touchdown_window(A,O1,O2,R,P,_,U), T > U.

repair_infeasible(A,O1,O2,R) :- region_bound(A,O1,O2,R,td_clear,Lo,_),
    safe_feature_limit(A,O1,O2,td_clear,FL,_), Lo > FL.
repair_infeasible(A,O1,O2,R) :- region_bound(A,O1,O2,R,td_clear,_,Hi),
    safe_feature_limit(A,O1,O2,td_clear,_,FH), Hi < FH.

%*! repair_feasible(A,O1,O2,R)
Region R can take the state.
*%
repair_feasible(A,O1,O2,R) :- repair_region(A,O1,O2,R), not repair_infeasible(A,O1,O2,R).

%*! region_cost(A,O1,O2,R,C)
Range-scaled cost of moving the given state into region R.
*%
region_cost(A,O1,O2,R,C) :- repair_feasible(A,O1,O2,R),
    C = #sum{ |T-V| * W,P : repair_target(A,O1,O2,R,P,T),
                            repair_from(A,O1,O2,P,V), repair_weight(A,O1,O2,P,W) }.

%*! repair_choice(A,O1,O2,R)
The region chosen for the repair (exactly one when the state is refused
and some region can take it).
*%
1 { repair_choice(A,O1,O2,R) : repair_feasible(A,O1,O2,R) } 1 :-
    refused(A,O1,O2), repair_feasible(A,O1,O2,_).

#minimize{ C,A,O1,O2 : repair_choice(A,O1,O2,R), region_cost(A,O1,O2,R,C) }.

%*! repair(A,O1,O2,P,V)
In the nearest allowed state, parameter P takes the value V (only the
parameters that change).
*%
repair(A,O1,O2,P,T) :- repair_choice(A,O1,O2,R), repair_target(A,O1,O2,R,P,T),
                       value(given,A,O1,O2,P,V), T != V.

%*! repair_cost(A,O1,O2,C)
The range-scaled cost of the chosen repair.
*%
repair_cost(A,O1,O2,C) :- repair_choice(A,O1,O2,R), region_cost(A,O1,O2,R,C).

%*! no_repair(A,O1,O2)
The given state is refused and no allowed region can take it.
*%
no_repair(A,O1,O2) :- refused(A,O1,O2), not repair_feasible(A,O1,O2,_).

#show repair/5.
#show repair_cost/4.
#show repair_choice/4.
#show no_repair/3.
