% =====================================================================
% start.lp -- does a sampled start match S_init?
%
% Input: holds(init,_,_) (the example's initial state, described by the
% vocabulary), holds(initial(I),_,_) of sampled instance I (its start,
% given in either form, state_given/1 of state_input.lp: the batch gives
% the compact measured/23), instance/1.  Loaded with the label files, so
% the start match is decided in the same grounding as the labels.
%
% The limits keep P3, P4 and P5 of every start equal to S_init's; P1 and
% P2 may differ near object2's edge, on purpose: starts partly over the
% edge are where the failures come from.  start_match/2 tells, per
% instance, whether all five aspects of its start equal S_init's.
% =====================================================================

#defined instance/1.

%*! start_described(I,A)
The start of instance I holds some predicate of aspect A.
*%
start_described(I,A) :- instance(I), holds(initial(I),A,_).

%*! start_differs(I,A)
Aspect A of instance I's start differs from S_init's (or one of the two
is not described).
*%
start_differs(I,A) :- instance(I), holds(initial(I),A,P), not holds(init,A,P).
start_differs(I,A) :- instance(I), state_given(initial(I)), holds(init,A,_),
    not start_described(I,A).

%*! start_match(I,M)
M = 1 when the start of instance I holds S_init's predicate in every
aspect, else 0 (only for instances whose start is given).
*%
start_match(I,0) :- start_differs(I,_).
start_match(I,1) :- instance(I), state_given(initial(I)), not start_differs(I,_).
