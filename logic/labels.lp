% =====================================================================
% labels.lp -- step 2: label sampled instances desired (1) or not (0).
%
% Input: instance/1 (schema.lp), holds/3 of the description files for
% the states goal and final(I), and optionally user_label_aspect/1.
%
% An instance I is desired when, for every labelling aspect A, its final
% state final(I) holds the same predicate as goal.  A labelling aspect
% that is not described in goal or in final(I) (missing measurements)
% counts as a mismatch: an instance is only desired on positive
% evidence.  Every rule joins one instance with the (per aspect single)
% predicates of goal, so a batch of N instances grounds in O(N).
% =====================================================================

%*! user_label_aspect(A)
Input: the user labels by aspect A; these facts replace the defaults.
*%

%*! default_label_aspect(A)
Aspects compared by default: p1 (connectedness) and p3 (orientation),
as in the paper.
*%
default_label_aspect(p1). default_label_aspect(p3).

% optional inputs (no warning when absent)
#defined user_label_aspect/1.
#defined instance/1.

%*! user_aspects
Some user_label_aspect/1 fact is given.
*%
user_aspects :- user_label_aspect(_).

%*! label_aspect(A)
A is an aspect compared when labelling.
*%
label_aspect(A) :- user_label_aspect(A).
label_aspect(A) :- default_label_aspect(A), not user_aspects.

%*! goal_described(A)
The state goal holds some predicate of aspect A.
*%
goal_described(A) :- holds(goal,A,_).

%*! label_mismatch(I,A)
Labelling aspect A of instance I's final state differs from goal's (or
is missing from one of them).
*%
label_mismatch(I,A) :- instance(I), label_aspect(A),
    holds(final(I),A,P), not holds(goal,A,P).
label_mismatch(I,A) :- instance(I), label_aspect(A),
    holds(goal,A,P), not holds(final(I),A,P).
% (a final state not described in A while goal is falls under the rule
% above: goal holds some P that final(I) does not)
label_mismatch(I,A) :- instance(I), label_aspect(A),
    not goal_described(A).

%*! mismatched(I)
Instance I differs from goal in some labelling aspect.
*%
mismatched(I) :- label_mismatch(I,_).

%*! label(I,L)
Label L of instance I: 1 desired (final state matches goal in every
labelling aspect), 0 undesired.
*%
label(I,1) :- instance(I), not mismatched(I).
label(I,0) :- instance(I), mismatched(I).

% --- plans of several releases (issue 23) ----------------------------
% A step of a plan releases object1 in the world that the earlier steps
% left: their objects lie where they came to rest.  A release of the
% step is desired only when every such object still holds its goal
% atoms at the end.  Input: kept_goal(K,A,P) (object K's goal atom P of
% aspect A) and kept_holds(I,K,A,P) (the vocabulary's description of
% object K at the end of instance I, derived in a grounding of its own
% pair: qsrsim.sample.kept).

#defined kept_goal/3.
#defined kept_holds/4.

%*! kept_goal(K,A,P)
Input: object K, placed by an earlier release of the plan, must hold
predicate P of aspect A (its goal atom).
*%

%*! kept_holds(I,K,A,P)
Input: at the end of instance I, earlier-placed object K holds
predicate P of aspect A (described over its own target).
*%

%*! kept_broken(I,K)
Instance I left earlier-placed object K without one of its goal atoms.
*%
kept_broken(I,K) :- instance(I), kept_goal(K,A,P), not kept_holds(I,K,A,P).

mismatched(I) :- kept_broken(I,_).
