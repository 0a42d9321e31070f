% =====================================================================
% plan.lp -- did an execution of a plan of several releases reach the
% goal?  (qsrsim plan, issue 23)
%
% Input: run(R) (an execution of the whole plan), goal_atom(O,A,P) (the
% task's goal: object O holds predicate P of aspect A) and
% end_holds(R,O,A,P) (at the end of run R, object O, described over its
% own target by the vocabulary, holds P of aspect A).
%
% Usage: qsrsim plan writes these facts for its K noisy executions and
% reads goal_reached/1; by hand:
%   python -m clingo logic/plan.lp ENDS.lp
% =====================================================================

#defined run/1.
#defined goal_atom/3.
#defined end_holds/4.

%*! run(R)
Input: R is an execution of the whole plan.
*%

%*! goal_atom(O,A,P)
Input: the task's goal says object O holds predicate P of aspect A.
*%

%*! end_holds(R,O,A,P)
Input: at the end of run R, object O (over its target) holds P of aspect A.
*%

%*! goal_missed(R,O,P)
At the end of run R, object O does not hold its goal atom P.
*%
goal_missed(R,O,P) :- run(R), goal_atom(O,A,P), not end_holds(R,O,A,P).

%*! goal_reached(R)
Run R ended with every goal atom holding.
*%
goal_reached(R) :- run(R), not goal_missed(R,_,_).

#show goal_missed/3.
#show goal_reached/1.
