% =====================================================================
% allowed.lp -- the Allowed/3 precondition (the paper's section IV-D, and
% a safe default).
%
% Input:  the facts of a RESULTS.lp written by `qsrsim fit` (N-Bins:
%         nbins/5, bin/8, sval/5, svallim/6, ...; the box model of
%         safe_boxes.lp: safe_model/3, box/7, box_score/7, ...; integer
%         units) and candidate release states, either one per (action,
%         objects):
%             release_state(A,O1,O2,P,V).
%         or many at once, each under its own key K:
%             candidate_state(K,A,O1,O2,P,V).
% Usage:  python -m clingo logic/allowed.lp RESULTS.lp candidate.lp
%         python -m clingo logic/allowed.lp RESULTS.lp candidate.lp -c allowed_mode=paper
%
% A parameter of the model missing from a candidate counts as 0.
% Values are integers in the units of params.lp (mm, mrad, mm/s, mrad/s).
%
% Two modes (#const allowed_mode):
%   safe (default)  allowed iff the state lies in a safe box
%                   (safe_boxes.lp): inside the step-2 limits and in a box
%                   of the state space whose success was measured, with the
%                   target precision met on held-out calibration data.
%                   allowed_by(A,O1,O2,safe_box).
%   paper           the paper's Conditions, strict to relaxed:
%     cond1  every parameter equals sVal within the tolerance of its unit;
%     cond2  every parameter lies inside SValLim (Lo <= V <= Hi);
%     cond3  the cumulative strength sum_P NB_P * StrengthScaled_P of the
%            bins the values fall in is > 0 (a value out of the range falls
%            in the first or last bin), i.e. N-Bins predicts desired.
%   allowed_by(A,O1,O2,C) names every condition that holds.
% The conditions are computed in both modes (condition/5); only the mode's
% rule decides allowed/3.
% =====================================================================

#include "params.lp".
#include "safe_boxes.lp".
#include "touchdown.lp".

% Inputs that a given run may lack (no warning when absent).
#defined release_state/5.
#defined candidate_state/6.
#defined nbins_model/3.
#defined nbins/5.
#defined bin/8.
#defined sval/5.
#defined svallim/6.

%*! #const sval_tol_mm=1.
Condition 1 tolerance (mm) of positions x, y, z: |V - sVal| <= this.
*%
#const sval_tol_mm = 1.
%*! #const sval_tol_mrad=1.
Condition 1 tolerance (mrad) of the angles roll, pitch, yaw.
*%
#const sval_tol_mrad = 1.
%*! #const sval_tol_mm_s=1.
Condition 1 tolerance (mm/s) of the linear velocities vx, vy, vz.
*%
#const sval_tol_mm_s = 1.
%*! #const sval_tol_mrad_s=1.
Condition 1 tolerance (mrad/s) of the angular velocities wx, wy, wz.
*%
#const sval_tol_mrad_s = 1.
%*! #const sval_tol_other=0.
Condition 1 tolerance of a model parameter that params.lp does not know.
*%
#const sval_tol_other = 0.
%*! #const allowed_mode=safe.
Which rule decides allowed/3: safe (the box model of safe_boxes.lp) or
paper (the paper's Conditions 1-3).
*%
#const allowed_mode = safe.

%*! #const td_sqrt_steps=40.
Newton steps allowed for the integer square root of touchdown.lp (and
repair.lp): about 25 reach isqrt(D) for any D below 2^31 from 46341.
*%
#const td_sqrt_steps = 40.

% --------------------------- tolerances -------------------------------

%*! sval_tolerance(P,T)
Condition 1 accepts |V - sVal| <= T for parameter P.
*%
sval_tolerance(P,sval_tol_mm)     :- param(P,_,mm,_).
sval_tolerance(P,sval_tol_mrad)   :- param(P,_,mrad,_).
sval_tolerance(P,sval_tol_mm_s)   :- param(P,_,mm_s,_).
sval_tolerance(P,sval_tol_mrad_s) :- param(P,_,mrad_s,_).
sval_tolerance(P,sval_tol_other)  :- nbins(_,_,_,P,_), not param(P).

% --------------------------- candidates -------------------------------

%*! given_value(K,A,O1,O2,P,V)
Candidate K for action A on O1, O2 gives parameter P the value V.
The single form release_state/5 is candidate K = given (a reserved key).
*%
given_value(given,A,O1,O2,P,V) :- release_state(A,O1,O2,P,V).
given_value(K,A,O1,O2,P,V)     :- candidate_state(K,A,O1,O2,P,V).

%*! candidate(K,A,O1,O2)
K is a candidate release state for action A on O1, O2.
*%
candidate(K,A,O1,O2) :- given_value(K,A,O1,O2,_,_).

%*! has_value(K,A,O1,O2,P)
Candidate K gives parameter P some value.
*%
has_value(K,A,O1,O2,P) :- given_value(K,A,O1,O2,P,_).

%*! value(K,A,O1,O2,P,V)
The value of parameter P in candidate K: the given one, 0 when omitted.
*%
value(K,A,O1,O2,P,V) :- given_value(K,A,O1,O2,P,V), nbins(A,O1,O2,P,_).
value(K,A,O1,O2,P,0) :- candidate(K,A,O1,O2), nbins(A,O1,O2,P,_),
                        not has_value(K,A,O1,O2,P).

%*! no_model(K,A,O1,O2)
Candidate K names an action and objects without N-Bins results.
*%
no_model(K,A,O1,O2) :- candidate(K,A,O1,O2), not nbins_model(A,O1,O2).

%*! unknown_parameter(K,A,O1,O2,P)
Candidate K gives a value to P, which is not a parameter of the model.
*%
unknown_parameter(K,A,O1,O2,P) :- given_value(K,A,O1,O2,P,_),
                                  nbins_model(A,O1,O2), not nbins(A,O1,O2,P,_).

%*! conflicting_value(K,A,O1,O2,P)
Candidate K gives parameter P two different values.
*%
conflicting_value(K,A,O1,O2,P) :- given_value(K,A,O1,O2,P,V),
                                  given_value(K,A,O1,O2,P,W), V < W.

%*! malformed(K,A,O1,O2)
Candidate K cannot be judged: no model, an unknown parameter or a
parameter with two values.  A malformed candidate is never allowed.
*%
malformed(K,A,O1,O2) :- no_model(K,A,O1,O2).
malformed(K,A,O1,O2) :- unknown_parameter(K,A,O1,O2,_).
malformed(K,A,O1,O2) :- conflicting_value(K,A,O1,O2,_).

% --------------------------- Condition 1 ------------------------------

%*! off_sval(K,A,O1,O2,P)
Parameter P of candidate K differs from sVal by more than its tolerance.
*%
off_sval(K,A,O1,O2,P) :- value(K,A,O1,O2,P,V), sval(A,O1,O2,P,S),
                         sval_tolerance(P,T), |V-S| > T.

%*! condition(K,A,O1,O2,C)
Candidate K (well formed) satisfies the paper's Condition C (cond1, cond2
or cond3).
*%
condition(K,A,O1,O2,cond1) :- candidate(K,A,O1,O2), nbins_model(A,O1,O2),
                          not malformed(K,A,O1,O2), not off_sval(K,A,O1,O2,_).

% --------------------------- Condition 2 ------------------------------

%*! candidate_outside_svallim(K,A,O1,O2,P)
Parameter P of candidate K lies outside its SValLim (below Lo or above Hi).
*%
candidate_outside_svallim(K,A,O1,O2,P) :- value(K,A,O1,O2,P,V),
                                          svallim(A,O1,O2,P,Lo,_), V < Lo.
candidate_outside_svallim(K,A,O1,O2,P) :- value(K,A,O1,O2,P,V),
                                          svallim(A,O1,O2,P,_,Hi), V > Hi.

condition(K,A,O1,O2,cond2) :- candidate(K,A,O1,O2), nbins_model(A,O1,O2),
                          not malformed(K,A,O1,O2),
                          not candidate_outside_svallim(K,A,O1,O2,_).

% --------------------------- Condition 3 ------------------------------

%*! bin_range(A,O1,O2,P,B,Lo,Hi)
A value V of P falls in bin B when Lo <= V <= Hi: the bounds of bin/8,
with bin 1 open below and the last bin (B = NB) open above (#inf, #sup).
Computed once per model, so a candidate joins its value with the bins
instead of deriving an atom per bin it is above or below.
*%
bin_range(A,O1,O2,P,1,#inf,Hi) :- bin(A,O1,O2,P,1,_,Hi,_),
    nbins(A,O1,O2,P,NB), 1 < NB.
bin_range(A,O1,O2,P,1,#inf,#sup) :- bin(A,O1,O2,P,1,_,_,_),
    nbins(A,O1,O2,P,1).
bin_range(A,O1,O2,P,B,Lo,Hi) :- bin(A,O1,O2,P,B,Lo,Hi,_), B > 1,
    nbins(A,O1,O2,P,NB), B < NB.
bin_range(A,O1,O2,P,B,Lo,#sup) :- bin(A,O1,O2,P,B,Lo,_,_), B > 1,
    nbins(A,O1,O2,P,B).

%*! above_lower(K,A,O1,O2,P,B)
The value of P in candidate K is not below bin B (bin 1 is open below).
Only derived for a parameter with two values (conflicting_value/5),
where a value may be above a bin and another below it.
*%
above_lower(K,A,O1,O2,P,1) :- value(K,A,O1,O2,P,_), bin(A,O1,O2,P,1,_,_,_),
                              conflicting_value(K,A,O1,O2,P).
above_lower(K,A,O1,O2,P,B) :- value(K,A,O1,O2,P,V), bin(A,O1,O2,P,B,Lo,_,_),
                              B > 1, V >= Lo, conflicting_value(K,A,O1,O2,P).

%*! below_upper(K,A,O1,O2,P,B)
The value of P in candidate K is not above bin B (the last bin is open
above).  Only derived for a parameter with two values.
*%
below_upper(K,A,O1,O2,P,B) :- value(K,A,O1,O2,P,_), bin(A,O1,O2,P,B,_,_,_),
                              nbins(A,O1,O2,P,B), conflicting_value(K,A,O1,O2,P).
below_upper(K,A,O1,O2,P,B) :- value(K,A,O1,O2,P,V), bin(A,O1,O2,P,B,_,Hi,_),
                              nbins(A,O1,O2,P,NB), B < NB, V <= Hi,
                              conflicting_value(K,A,O1,O2,P).

%*! in_bin(K,A,O1,O2,P,B)
The value of P in candidate K falls in bin B (exactly one B per P).
*%
in_bin(K,A,O1,O2,P,B) :- value(K,A,O1,O2,P,V), bin_range(A,O1,O2,P,B,Lo,Hi),
                         Lo <= V, V <= Hi, not conflicting_value(K,A,O1,O2,P).
in_bin(K,A,O1,O2,P,B) :- above_lower(K,A,O1,O2,P,B), below_upper(K,A,O1,O2,P,B).

%*! candidate_cumulative_strength(K,A,O1,O2,Sum)
Sum over the parameters P of NB_P times the scaled strength of the bin the
value of P falls in: the paper's CumulativeStrength times
strength_scale * sum_P NB_P.
*%
candidate_cumulative_strength(K,A,O1,O2,Sum) :-
    candidate(K,A,O1,O2), nbins_model(A,O1,O2),
    Sum = #sum{ NB*S,P : in_bin(K,A,O1,O2,P,B), nbins(A,O1,O2,P,NB),
                         bin(A,O1,O2,P,B,_,_,S) }.

condition(K,A,O1,O2,cond3) :- candidate_cumulative_strength(K,A,O1,O2,Sum), Sum > 0,
                          not malformed(K,A,O1,O2).

%*! bin_contribution(K,A,O1,O2,P,B,C)
Why (paper mode): the value of P in candidate K falls in bin B, adding
C = NB_P * StrengthScaled to the cumulative strength.
*%
bin_contribution(K,A,O1,O2,P,B,NB*S) :- in_bin(K,A,O1,O2,P,B), nbins(A,O1,O2,P,NB),
                                        bin(A,O1,O2,P,B,_,_,S).

% --------------------------- Allowed ----------------------------------

%*! condition_rank(C,R)
Strictness of the paper's conditions: cond1 (1) to cond3 (3).
*%
condition_rank(cond1,1). condition_rank(cond2,2). condition_rank(cond3,3).

%*! mode_rule(K,A,O1,O2,R)
Rule R of the chosen mode holds for candidate K: safe_box in mode safe,
the paper's conditions in mode paper.
*%
mode_rule(K,A,O1,O2,safe_box) :- safe_rule(K,A,O1,O2), allowed_mode = safe.
mode_rule(K,A,O1,O2,C) :- condition(K,A,O1,O2,C), allowed_mode = paper.

%*! unknown_mode(M)
allowed_mode is neither safe nor paper: nothing is allowed.
*%
unknown_mode(allowed_mode) :- allowed_mode != safe, allowed_mode != paper.

%*! candidate_allowed(K,A,O1,O2)
Candidate K is allowed by the rule of the chosen mode.
*%
candidate_allowed(K,A,O1,O2) :- mode_rule(K,A,O1,O2,_).

%*! candidate_allowed_by(K,A,O1,O2,R)
Candidate K is allowed by R (safe_box, or every condition cond1..cond3 that
holds in mode paper).
*%
candidate_allowed_by(K,A,O1,O2,R) :- mode_rule(K,A,O1,O2,R).

%*! candidate_preferred_condition(K,A,O1,O2,C)
Mode paper: C is the strictest condition that candidate K satisfies.
*%
candidate_preferred_condition(K,A,O1,O2,C) :-
    candidate_allowed(K,A,O1,O2), allowed_mode = paper,
    R = #min{ D : condition(K,A,O1,O2,D2), condition_rank(D2,D) },
    condition_rank(C,R).

%*! candidate_refused(K,A,O1,O2)
Candidate K is not allowed in the chosen mode.
*%
candidate_refused(K,A,O1,O2) :- candidate(K,A,O1,O2), not candidate_allowed(K,A,O1,O2).

%*! candidate_refusing_bin(K,A,O1,O2,P,B,C)
Why not (mode paper): refused candidate K has P in bin B of negative
contribution C.
*%
candidate_refusing_bin(K,A,O1,O2,P,B,C) :- candidate_refused(K,A,O1,O2),
    allowed_mode = paper, bin_contribution(K,A,O1,O2,P,B,C), C < 0.

% ---------------- the single candidate release_state/5 ----------------

%*! allowed(A,O1,O2)
The release state given by release_state/5 is allowed for action A on O1, O2.
*%
allowed(A,O1,O2) :- candidate_allowed(given,A,O1,O2).

%*! allowed_by(A,O1,O2,R)
The given release state is allowed by R: safe_box (mode safe) or cond1,
cond2, cond3 (mode paper; every one that holds).
*%
allowed_by(A,O1,O2,R) :- candidate_allowed_by(given,A,O1,O2,R).

%*! preferred_condition(A,O1,O2,C)
Mode paper: the strictest condition that the given release state satisfies.
*%
preferred_condition(A,O1,O2,C) :- candidate_preferred_condition(given,A,O1,O2,C).

%*! refused(A,O1,O2)
The given release state is not allowed in the chosen mode.
*%
refused(A,O1,O2) :- candidate_refused(given,A,O1,O2).

%*! condition_holds(A,O1,O2,C)
The paper's condition C holds for the given state (shown in both modes).
*%
condition_holds(A,O1,O2,C) :- condition(given,A,O1,O2,C).

%*! outside_svallim(A,O1,O2,P)
Parameter P of the given release state lies outside its SValLim.
*%
outside_svallim(A,O1,O2,P) :- candidate_outside_svallim(given,A,O1,O2,P).

%*! cumulative_strength(A,O1,O2,Sum)
The scaled cumulative strength of the given release state (> 0: Condition 3).
*%
cumulative_strength(A,O1,O2,Sum) :- candidate_cumulative_strength(given,A,O1,O2,Sum).

%*! refusing_bin(A,O1,O2,P,B,C)
Why not (mode paper): P of the refused given state falls in bin B, which
contributes C < 0 to the cumulative strength.
*%
refusing_bin(A,O1,O2,P,B,C) :- candidate_refusing_bin(given,A,O1,O2,P,B,C).

%*! refused_outside_limits(A,O1,O2,P)
Why not (mode safe): P of the refused given state is outside the step-2 limits.
*%
refused_outside_limits(A,O1,O2,P) :- refused(A,O1,O2), allowed_mode = safe,
                                     outside_limits(given,A,O1,O2,P).

%*! refused_in_box(A,O1,O2,B,S,K,N)
Why not (mode safe): the refused given state lies in box B of score S
(permille), below the threshold; K of its N training instances were desired.
*%
refused_in_box(A,O1,O2,B,S,K,N) :- refused(A,O1,O2), allowed_mode = safe,
    in_unsafe_box(given,A,O1,O2,B,S), box_score(A,O1,O2,B,S,K,N).

%*! refused_box_bound(A,O1,O2,P,Lo,Hi)
Why not (mode safe): the unsafe box of the given state bounds P to Lo..Hi,
narrower than the limits.
*%
refused_box_bound(A,O1,O2,P,Lo,Hi) :- refused_in_box(A,O1,O2,B,_,_,_),
    box(A,O1,O2,B,P,Lo,Hi), safe_limit(A,O1,O2,P,L,H), (Lo,Hi) != (L,H).
refused_box_bound(A,O1,O2,F,Lo,Hi) :- refused_in_box(A,O1,O2,B,_,_,_),
    box(A,O1,O2,B,F,Lo,Hi), safe_feature_limit(A,O1,O2,F,L,H), (Lo,Hi) != (L,H).

%*! admitted_by(A,O1,O2,B,D,F)
The given state is allowed by certified box B: D certification releases
fell in B, and F of them did not land desired (safe_boxes.lp).
*%
admitted_by(A,O1,O2,B,D,F) :- admitted_by(given,A,O1,O2,B,D,F).

%*! certification(A,O1,O2,K,D,S,L,T)
Mode safe, certified results: the first K boxes of the candidate region
are certified, D releases drawn inside them, S desired, exact lower bound
L permille, the T-th certification of the region.
*%
certification(A,O1,O2,K,D,S,L,T) :- safe_certified(A,O1,O2,K,D,S,L,T),
                                     allowed_mode = safe.

%*! touchdown_point(A,O1,O2,F,V)
The given state comes down through object2's surface height at F = V (mm),
F in td_x, td_y, td_margin its distance inside the outline and td_clear
its distance outside the nearest clutter footprint (only when
the box model bounds them and the state lies inside the step-2 limits; see
touchdown.lp).
*%
touchdown_point(A,O1,O2,F,V) :- feature_value(given,A,O1,O2,F,V),
    safe_feature_limit(A,O1,O2,F,_,_).

%*! candidate_condition(K,A,O1,O2,C)
Shown for batch candidates K: the paper's condition C holds (both modes).
*%
%*! no_safe_model(A,O1,O2)
Shown in mode safe: the results hold no safe box, so nothing is allowed
(see safe_boxes.lp).
*%

#show allowed/3.
#show allowed_by/4.
#show preferred_condition/4.
#show refused/3.
#show condition_holds/4.
#show outside_svallim/4.
#show cumulative_strength/4.
#show refusing_bin/6.
#show refused_outside_limits/4.
#show refused_in_box/7.
#show refused_box_bound/6.
#show touchdown_point/5.
#show admitted_by/6.
#show certification/8.
#show no_safe_model(A,O1,O2) : no_safe_model(A,O1,O2), allowed_mode = safe.
#show unknown_mode/1.
#show unknown_parameter(A,O1,O2,P) : unknown_parameter(given,A,O1,O2,P).
#show conflicting_value(A,O1,O2,P) : conflicting_value(given,A,O1,O2,P).
#show no_model(A,O1,O2) : no_model(given,A,O1,O2).
#show candidate_allowed(K,A,O1,O2) : candidate_allowed(K,A,O1,O2), K != given.
#show candidate_allowed_by(K,A,O1,O2,C) : candidate_allowed_by(K,A,O1,O2,C), K != given.
#show candidate_condition(K,A,O1,O2,C) : condition(K,A,O1,O2,C), K != given.
#show candidate_preferred_condition(K,A,O1,O2,C) :
      candidate_preferred_condition(K,A,O1,O2,C), K != given.
#show candidate_refused(K,A,O1,O2) : candidate_refused(K,A,O1,O2), K != given.
#show candidate_outside_svallim(K,A,O1,O2,P) :
      candidate_outside_svallim(K,A,O1,O2,P), K != given.
#show candidate_cumulative_strength(K,A,O1,O2,S) :
      candidate_cumulative_strength(K,A,O1,O2,S), K != given.
#show unknown_parameter(K,A,O1,O2,P) : unknown_parameter(K,A,O1,O2,P), K != given.
#show conflicting_value(K,A,O1,O2,P) : conflicting_value(K,A,O1,O2,P), K != given.
