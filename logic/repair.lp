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
% =====================================================================

#defined safe_limit/6.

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

%*! repair_target(A,O1,O2,R,P,T)
The nearest value to the (clamped) given value of P inside region R.
*%
repair_target(A,O1,O2,R,P,Lo) :- region_inner(A,O1,O2,R,P,Lo,_),
    repair_from(A,O1,O2,P,V), V < Lo.
repair_target(A,O1,O2,R,P,Hi) :- region_inner(A,O1,O2,R,P,Lo,Hi),
    repair_from(A,O1,O2,P,V), V > Hi, V >= Lo.
repair_target(A,O1,O2,R,P,V) :- region_inner(A,O1,O2,R,P,Lo,Hi),
    repair_from(A,O1,O2,P,V), Lo <= V, V <= Hi.

%*! region_cost(A,O1,O2,R,C)
Range-scaled cost of moving the given state into region R.
*%
region_cost(A,O1,O2,R,C) :- repair_region(A,O1,O2,R),
    C = #sum{ |T-V| * W,P : repair_target(A,O1,O2,R,P,T),
                            repair_from(A,O1,O2,P,V), repair_weight(A,O1,O2,P,W) }.

%*! repair_choice(A,O1,O2,R)
The region chosen for the repair (exactly one when the state is refused
and some region exists).
*%
1 { repair_choice(A,O1,O2,R) : repair_region(A,O1,O2,R) } 1 :-
    refused(A,O1,O2), repair_region(A,O1,O2,_).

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
The given state is refused and no allowed region exists to move it to.
*%
no_repair(A,O1,O2) :- refused(A,O1,O2), not repair_region(A,O1,O2,_).

#show repair/5.
#show repair_cost/4.
#show repair_choice/4.
#show no_repair/3.
