% =====================================================================
% connectedness.lp -- aspect P1: how object1 is connected to object2.
%
% Input: object2/2, top_height/2, floor_height/2 (containers),
% ground_height/1 (schema.lp), heights/4 of state_input.lp (a full-form
% state) or measured/23 (a compact one), and the
% rcc8/4 relation and footprint/4 class of rcc8.lp.
%
% A predicate combines a vertical band of object1's lowest point L (and
% highest point U) relative to object2 with the footprint class of the
% xy projections.  With h = top_height, e = contact_tol, g = ground:
%
%   support   above  L > h+e          | level |L-h| <= e
%             sunk   L < h-e, U >= h-e | below L < h-e, U < h-e
%   container (r = top_height is the rim, f = floor_height)
%             above  L > r+e          | at_rim |L-r| <= e
%             in_band L < r-e, L >= f-e | below L < r-e, L < f-e
%
% The container bands are written as a decision list (each row the
% negation of the rows before it), so they stay exhaustive and disjoint
% for degenerate containers too (floor at or above the rim: in_band is
% then empty and everything under the rim is below).  A container
% without floor_height/2 takes the ground as its floor.
%
% Footprint classes (rcc8.lp): within, partial, covering, apart.  Each
% (band, class) cell maps to exactly one predicate, so exactly one
% holds(S,p1,_) per state.
% =====================================================================

%*! contact_tol
Distance (mm) within which object1's lowest point counts as level with a
surface height (table top, rim, ground).  Default 5.
*%
#const contact_tol = 5.

% optional inputs (no warning when absent)
#defined floor_height/2.
#defined ground_height/1.

%*! ground(G)
Height G (mm) of the world floor: ground_height/1, or 0 when absent.
*%
ground(G) :- ground_height(G).
ground(0) :- not ground_height(_).

%*! container_floor(O2,F)
Floor height F (mm) of container O2: floor_height/2, or the ground.
*%
container_floor(O2,F) :- object2(O2,container), floor_height(O2,F).
container_floor(O2,G) :- object2(O2,container), not floor_height(O2,_),
    ground(G).

%*! vband_range(O2,B,Llo,Lhi,Ulo,Uhi)
Object1 is in vertical band B of object2 when its lowest point L is in
Llo..Lhi and its highest point U in Ulo..Uhi (#inf/#sup: unbounded).
The rows are the band conditions above with the strict comparisons of
integers written as bounds (L > h+e is L >= h+e+1), computed once per
scene instead of once per state.
*%
vband_range(O2,above,H+contact_tol+1,#sup,#inf,#sup) :- object2(O2,_),
    top_height(O2,H).
% support
vband_range(O2,level,H-contact_tol,H+contact_tol,#inf,#sup) :-
    object2(O2,support), top_height(O2,H).
vband_range(O2,sunk,#inf,H-contact_tol-1,H-contact_tol,#sup) :-
    object2(O2,support), top_height(O2,H).
vband_range(O2,below,#inf,H-contact_tol-1,#inf,H-contact_tol-1) :-
    object2(O2,support), top_height(O2,H).
% container: L < r-e and L >= f-e; L < r-e and L < f-e
vband_range(O2,at_rim,R-contact_tol,R+contact_tol,#inf,#sup) :-
    object2(O2,container), top_height(O2,R).
vband_range(O2,in_band,F-contact_tol,R-contact_tol-1,#inf,#sup) :-
    object2(O2,container), top_height(O2,R), container_floor(O2,F).
vband_range(O2,below,#inf,R-contact_tol-1,#inf,#sup) :-
    object2(O2,container), top_height(O2,R), container_floor(O2,F), R <= F.
vband_range(O2,below,#inf,F-contact_tol-1,#inf,#sup) :-
    object2(O2,container), top_height(O2,R), container_floor(O2,F), R > F.

%*! vband(S,O1,O2,B)
Vertical band B of object1 relative to object2 in state S: above, level,
sunk, below (support); above, at_rim, in_band, below (container).
Decided for every state with heights/4.
*%
vband(S,O1,O2,B) :- heights(S,O1,L,U),
    vband_range(O2,B,L1,L2,U1,U2), L1 <= L, L <= L2, U1 <= U, U <= U2.
% the compact form, read without the heights/4 atom (state_input.lp)
vband(S,O1,O2,B) :- object1(O1),
    measured(S,Q1,Q2,L,U,Q5,Q6,Q7,Q8,Q9,Q10,Q11,Q12,Q13,Q14,Q15,Q16,Q17,Q18,Q19,Q20,Q21,Q22),
    vband_range(O2,B,L1,L2,U1,U2), L1 <= L, L <= L2, U1 <= U, U <= U2.

%*! on_ground(S,O1)
Object1's lowest point is at most contact_tol above the ground.
*%
on_ground(S,O1) :- heights(S,O1,L,_), ground(G), L <= G + contact_tol.
on_ground(S,O1) :- object1(O1),
    measured(S,Q1,Q2,L,U,Q5,Q6,Q7,Q8,Q9,Q10,Q11,Q12,Q13,Q14,Q15,Q16,Q17,Q18,Q19,Q20,Q21,Q22),
    ground(G),
    L <= G + contact_tol.

%*! holds(S,p1,P)
P is the connectedness predicate of state S (exactly one per state).
*%

% --- above object2 (its top, or a container's rim) -------------------
%*! vocabulary(Aspect,Name,Arity,Meaning)
Predicate Name/Arity of aspect Aspect belongs to the description
vocabulary; Meaning says what it means (listed by qsrsim vocabulary).
*%
vocabulary(p1,over,2,"lowest point above object2's height and xy projection a non-tangential proper part of object2's (the paper's Over)").
holds(S,p1,over(O1,O2)) :- vband(S,O1,O2,above), rcc8(S,O1,O2,ntpp).
vocabulary(p1,over_edge,2,"above object2 with the xy projection inside object2's but touching its boundary (tpp or eq)").
holds(S,p1,over_edge(O1,O2)) :- vband(S,O1,O2,above), rcc8(S,O1,O2,tpp).
holds(S,p1,over_edge(O1,O2)) :- vband(S,O1,O2,above), rcc8(S,O1,O2,eq).
vocabulary(p1,partly_over,2,"above object2 with the xy projection partly overlapping object2's (po)").
holds(S,p1,partly_over(O1,O2)) :- vband(S,O1,O2,above), footprint(S,O1,O2,partial).
vocabulary(p1,over_covering,2,"above object2 with the xy projection containing object2's (tppi or ntppi)").
holds(S,p1,over_covering(O1,O2)) :- vband(S,O1,O2,above), footprint(S,O1,O2,covering).
vocabulary(p1,above_beside,2,"higher than object2 but beside it in xy (dc or ec)").
holds(S,p1,above_beside(O1,O2)) :- vband(S,O1,O2,above), footprint(S,O1,O2,apart).

% --- level with the top of a support ---------------------------------
vocabulary(p1,on,2,"resting on object2's top: lowest point level with it, xy projection within object2's").
holds(S,p1,on(O1,O2)) :- vband(S,O1,O2,level), footprint(S,O1,O2,within).
vocabulary(p1,overhanging,2,"level with object2's top but only partly over it (partial support)").
holds(S,p1,overhanging(O1,O2)) :- vband(S,O1,O2,level), footprint(S,O1,O2,partial).
vocabulary(p1,on_covering,2,"level with object2's top with the xy projection containing object2's").
holds(S,p1,on_covering(O1,O2)) :- vband(S,O1,O2,level), footprint(S,O1,O2,covering).
vocabulary(p1,level_beside,2,"lowest point level with object2's top or rim but beside it in xy").
holds(S,p1,level_beside(O1,O2)) :- vband(S,O1,O2,level), footprint(S,O1,O2,apart).
holds(S,p1,level_beside(O1,O2)) :- vband(S,O1,O2,at_rim), footprint(S,O1,O2,apart).

% --- reaching below the top of a support -----------------------------
vocabulary(p1,penetrating,2,"lowest point below object2's top, highest not, xy projections overlapping").
holds(S,p1,penetrating(O1,O2)) :- vband(S,O1,O2,sunk), footprint(S,O1,O2,C),
    C != apart.
vocabulary(p1,beside,2,"next to object2: lower than its top (or inside a container's height range) and apart in xy").
holds(S,p1,beside(O1,O2)) :- vband(S,O1,O2,sunk), footprint(S,O1,O2,apart).
holds(S,p1,beside(O1,O2)) :- vband(S,O1,O2,in_band), footprint(S,O1,O2,apart).

% --- at the rim of / inside a container ------------------------------
vocabulary(p1,on_rim,2,"lowest point level with a container's rim, xy projections overlapping").
holds(S,p1,on_rim(O1,O2)) :- vband(S,O1,O2,at_rim), footprint(S,O1,O2,C),
    C != apart.
vocabulary(p1,inside,2,"within a container: lowest point between floor and rim, xy projection within the container's").
holds(S,p1,inside(O1,O2)) :- vband(S,O1,O2,in_band), footprint(S,O1,O2,within).
vocabulary(p1,caught_on_wall,2,"between a container's floor and rim but only partly within (or covering) its xy projection").
holds(S,p1,caught_on_wall(O1,O2)) :- vband(S,O1,O2,in_band), footprint(S,O1,O2,partial).
holds(S,p1,caught_on_wall(O1,O2)) :- vband(S,O1,O2,in_band), footprint(S,O1,O2,covering).

% --- wholly below object2 (its top, or a container's floor) ----------
vocabulary(p1,under,2,"wholly below object2's top (or a container's floor) with the xy projections overlapping").
holds(S,p1,under(O1,O2)) :- vband(S,O1,O2,below), footprint(S,O1,O2,C),
    C != apart.
vocabulary(p1,fallen_off,2,"lying on the ground beside object2 (below it, apart in xy, lowest point at ground level)").
holds(S,p1,fallen_off(O1,O2)) :- vband(S,O1,O2,below), footprint(S,O1,O2,apart), on_ground(S,O1).
vocabulary(p1,below_beside,2,"lower than object2 and beside it in xy, but not on the ground").
holds(S,p1,below_beside(O1,O2)) :- vband(S,O1,O2,below), footprint(S,O1,O2,apart),
    not on_ground(S,O1).
