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

%*! described(S,A)
State S holds some predicate of aspect A.
*%
described(S,A) :- holds(S,A,_).

%*! label_mismatch(I,A)
Labelling aspect A of instance I's final state differs from goal's (or
is missing from one of them).
*%
label_mismatch(I,A) :- instance(I), label_aspect(A),
    holds(final(I),A,P), not holds(goal,A,P).
label_mismatch(I,A) :- instance(I), label_aspect(A),
    holds(goal,A,P), not holds(final(I),A,P).
label_mismatch(I,A) :- instance(I), label_aspect(A),
    not described(final(I),A).
label_mismatch(I,A) :- instance(I), label_aspect(A),
    not described(goal,A).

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
