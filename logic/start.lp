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

%*! init_several(A)
S_init holds more than one predicate of aspect A (possible only with odd
constants).
*%
init_several(A) :- holds(init,A,P), holds(init,A,Q), P != Q.

%*! init_single(A,P)
P is the one predicate S_init holds in aspect A (the usual case).
*%
init_single(A,P) :- holds(init,A,P), not init_several(A).

%*! start_described(I,A)
The start of instance I holds some predicate of aspect A, for the aspects
in which S_init holds several (init_several/1; elsewhere
start_differs/2 needs no such atom).
*%
start_described(I,A) :- init_several(A), instance(I), holds(initial(I),A,_).

%*! start_differs(I,A)
Aspect A of instance I's start differs from S_init's (or one of the two
is not described).
*%
start_differs(I,A) :- instance(I), holds(initial(I),A,P), not holds(init,A,P).
% S_init holds the one predicate P: a start without P holds none of A or
% another one, which differs either way
start_differs(I,A) :- instance(I), state_given(initial(I)), init_single(A,P),
    not holds(initial(I),A,P).
start_differs(I,A) :- instance(I), state_given(initial(I)), init_several(A),
    not start_described(I,A).

%*! start_match(I,M)
M = 1 when the start of instance I holds S_init's predicate in every
aspect, else 0 (only for instances whose start is given).
*%
start_match(I,0) :- start_differs(I,_).
start_match(I,1) :- instance(I), state_given(initial(I)), not start_differs(I,_).
