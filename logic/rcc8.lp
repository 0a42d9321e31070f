% =====================================================================
% rcc8.lp -- RCC-8 relation between the xy projections of object1 and
% object2 (their convex hulls, measured by Python as areas and gaps).
%
% Input: xy_pair/8 of state_input.lp (from xy_area/3, xy_overlap/4,
% xy_gap/4, xy_boundary_gap/4 of schema.lp, or measured/23).
% rcc8/4 is a helper relation for connectedness.lp; it is not one of
% the five aspects and declares no vocabulary/4 fact.
%
% Decision list (G gap, Ov overlap, A1/A2 areas, B boundary gap):
%   G >  touch_tol                      -> dc
%   G <= touch_tol, Ov <= area_tol      -> ec
%   otherwise with in1 := A1-Ov <= area_tol, in2 := A2-Ov <= area_tol:
%     in1 and in2                       -> eq
%     in1 only, B <= touch_tol / > it   -> tpp / ntpp
%     in2 only, B <= touch_tol / > it   -> tppi / ntppi
%     neither                           -> po
% Every branch is the negation of the ones before it, so for each state
% with all four measurements exactly one relation holds.
% =====================================================================

%*! touch_tol
Gap (mm) between the xy hulls, or between their boundaries, up to which
the hulls count as touching.  Default 2.
*%
#const touch_tol = 2.

%*! area_tol
Area (mm2) up to which an area difference (or an overlap) counts as zero.
Default 20.
*%
#const area_tol = 20.

%*! rcc8(S,O1,O2,R)
RCC-8 relation R (dc, ec, po, eq, tpp, ntpp, tppi, ntppi) of object1's
xy hull to object2's xy hull in state S; exactly one per state.  Each
rule is one row of the decision list above, spelled out on the one
xy_pair/8 of the state (in1: A1-Ov <= area_tol, in2: A2-Ov <= area_tol).
*%
rcc8(S,O1,O2,dc) :- xy_pair(S,O1,O2,_,_,_,G,_), G > touch_tol.
rcc8(S,O1,O2,ec) :- xy_pair(S,O1,O2,_,_,Ov,G,_), G <= touch_tol,
    Ov <= area_tol.
% overlapping hulls (G <= touch_tol, Ov > area_tol) from here on
rcc8(S,O1,O2,eq) :- xy_pair(S,O1,O2,A1,A2,Ov,G,_), G <= touch_tol,
    Ov > area_tol, A1 - Ov <= area_tol, A2 - Ov <= area_tol.
rcc8(S,O1,O2,tpp) :- xy_pair(S,O1,O2,A1,A2,Ov,G,B), G <= touch_tol,
    Ov > area_tol, A1 - Ov <= area_tol, A2 - Ov > area_tol,
    B <= touch_tol.
rcc8(S,O1,O2,ntpp) :- xy_pair(S,O1,O2,A1,A2,Ov,G,B), G <= touch_tol,
    Ov > area_tol, A1 - Ov <= area_tol, A2 - Ov > area_tol,
    B > touch_tol.
rcc8(S,O1,O2,tppi) :- xy_pair(S,O1,O2,A1,A2,Ov,G,B), G <= touch_tol,
    Ov > area_tol, A2 - Ov <= area_tol, A1 - Ov > area_tol,
    B <= touch_tol.
rcc8(S,O1,O2,ntppi) :- xy_pair(S,O1,O2,A1,A2,Ov,G,B), G <= touch_tol,
    Ov > area_tol, A2 - Ov <= area_tol, A1 - Ov > area_tol,
    B > touch_tol.
rcc8(S,O1,O2,po) :- xy_pair(S,O1,O2,A1,A2,Ov,G,_), G <= touch_tol,
    Ov > area_tol, A1 - Ov > area_tol, A2 - Ov > area_tol.

%*! footprint_class(R,C)
Coarse class C of RCC-8 relation R: within (ntpp, tpp, eq), partial (po),
covering (tppi, ntppi), apart (dc, ec).
*%
footprint_class(ntpp,within). footprint_class(tpp,within).
footprint_class(eq,within).   footprint_class(po,partial).
footprint_class(tppi,covering). footprint_class(ntppi,covering).
footprint_class(dc,apart).    footprint_class(ec,apart).

%*! footprint(S,O1,O2,C)
Coarse footprint class C of object1 over object2 in state S (see
footprint_class/2); exactly one per state.
*%
footprint(S,O1,O2,C) :- rcc8(S,O1,O2,R), footprint_class(R,C).
