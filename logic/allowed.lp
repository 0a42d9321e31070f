% =====================================================================
% allowed.lp -- the Allowed/3 precondition of the paper (section IV-D).
%
% Input:  the N-Bins facts of a RESULTS.lp written by `qsrsim fit`
%         (nbins/5, bin/8, sval/5, svallim/6, ...; integer units) and
%         candidate release states, either one per (action, objects):
%             release_state(A,O1,O2,P,V).
%         or many at once, each under its own key K:
%             candidate_state(K,A,O1,O2,P,V).
% Usage:  python -m clingo logic/allowed.lp RESULTS.lp candidate.lp
%
% A parameter of the model missing from a candidate counts as 0.
% Values are integers in the units of params.lp (mm, mrad, mm/s, mrad/s).
% Conditions, strict to relaxed:
%   1  every parameter equals sVal within the tolerance of its unit;
%   2  every parameter lies inside SValLim (Lo <= V <= Hi);
%   3  the cumulative strength sum_P NB_P * StrengthScaled_P of the bins
%      the values fall in is > 0 (a value out of the range falls in the
%      first or last bin), i.e. N-Bins predicts the state desired.
% =====================================================================

#include "params.lp".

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
Candidate K (well formed) satisfies Condition C of Allowed/3.
*%
condition(K,A,O1,O2,1) :- candidate(K,A,O1,O2), nbins_model(A,O1,O2),
                          not malformed(K,A,O1,O2), not off_sval(K,A,O1,O2,_).

% --------------------------- Condition 2 ------------------------------

%*! candidate_outside_svallim(K,A,O1,O2,P)
Parameter P of candidate K lies outside its SValLim (below Lo or above Hi).
*%
candidate_outside_svallim(K,A,O1,O2,P) :- value(K,A,O1,O2,P,V),
                                          svallim(A,O1,O2,P,Lo,_), V < Lo.
candidate_outside_svallim(K,A,O1,O2,P) :- value(K,A,O1,O2,P,V),
                                          svallim(A,O1,O2,P,_,Hi), V > Hi.

condition(K,A,O1,O2,2) :- candidate(K,A,O1,O2), nbins_model(A,O1,O2),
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

condition(K,A,O1,O2,3) :- candidate_cumulative_strength(K,A,O1,O2,Sum), Sum > 0,
                          not malformed(K,A,O1,O2).

% --------------------------- Allowed ----------------------------------

%*! candidate_allowed(K,A,O1,O2)
Candidate K satisfies at least one condition of Allowed/3.
*%
candidate_allowed(K,A,O1,O2) :- condition(K,A,O1,O2,_).

%*! candidate_allowed_by(K,A,O1,O2,C)
Candidate K is allowed by Condition C (every condition that holds).
*%
candidate_allowed_by(K,A,O1,O2,C) :- condition(K,A,O1,O2,C).

%*! candidate_preferred_condition(K,A,O1,O2,C)
C is the strictest (smallest) condition that candidate K satisfies.
*%
candidate_preferred_condition(K,A,O1,O2,C) :-
    candidate_allowed(K,A,O1,O2), C = #min{ D : condition(K,A,O1,O2,D) }.

%*! candidate_refused(K,A,O1,O2)
Candidate K satisfies no condition.
*%
candidate_refused(K,A,O1,O2) :- candidate(K,A,O1,O2), not candidate_allowed(K,A,O1,O2).

% ---------------- the single candidate release_state/5 ----------------

%*! allowed(A,O1,O2)
The release state given by release_state/5 is allowed for action A on O1, O2.
*%
allowed(A,O1,O2) :- candidate_allowed(given,A,O1,O2).

%*! allowed_by(A,O1,O2,C)
The given release state satisfies Condition C (1, 2 or 3).
*%
allowed_by(A,O1,O2,C) :- candidate_allowed_by(given,A,O1,O2,C).

%*! preferred_condition(A,O1,O2,C)
The strictest condition that the given release state satisfies.
*%
preferred_condition(A,O1,O2,C) :- candidate_preferred_condition(given,A,O1,O2,C).

%*! refused(A,O1,O2)
The given release state satisfies none of the three conditions.
*%
refused(A,O1,O2) :- candidate_refused(given,A,O1,O2).

%*! outside_svallim(A,O1,O2,P)
Parameter P of the given release state lies outside its SValLim.
*%
outside_svallim(A,O1,O2,P) :- candidate_outside_svallim(given,A,O1,O2,P).

%*! cumulative_strength(A,O1,O2,Sum)
The scaled cumulative strength of the given release state (> 0: Condition 3).
*%
cumulative_strength(A,O1,O2,Sum) :- candidate_cumulative_strength(given,A,O1,O2,Sum).

#show allowed/3.
#show allowed_by/4.
#show preferred_condition/4.
#show refused/3.
#show outside_svallim/4.
#show cumulative_strength/4.
#show unknown_parameter(A,O1,O2,P) : unknown_parameter(given,A,O1,O2,P).
#show conflicting_value(A,O1,O2,P) : conflicting_value(given,A,O1,O2,P).
#show no_model(A,O1,O2) : no_model(given,A,O1,O2).
#show candidate_allowed(K,A,O1,O2) : candidate_allowed(K,A,O1,O2), K != given.
#show candidate_allowed_by(K,A,O1,O2,C) : candidate_allowed_by(K,A,O1,O2,C), K != given.
#show candidate_preferred_condition(K,A,O1,O2,C) :
      candidate_preferred_condition(K,A,O1,O2,C), K != given.
#show candidate_refused(K,A,O1,O2) : candidate_refused(K,A,O1,O2), K != given.
#show candidate_outside_svallim(K,A,O1,O2,P) :
      candidate_outside_svallim(K,A,O1,O2,P), K != given.
#show candidate_cumulative_strength(K,A,O1,O2,S) :
      candidate_cumulative_strength(K,A,O1,O2,S), K != given.
#show unknown_parameter(K,A,O1,O2,P) : unknown_parameter(K,A,O1,O2,P), K != given.
#show conflicting_value(K,A,O1,O2,P) : conflicting_value(K,A,O1,O2,P), K != given.
