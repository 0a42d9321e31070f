% =====================================================================
% safe_boxes.lp -- the safe default rule of Allowed/3 (included by
% allowed.lp; it reads allowed.lp's value/6, candidate/4, malformed/4, and
% touchdown.lp's feature_value/6).
%
% Input facts written by `qsrsim fit` (integer units, see params.lp):
%   safe_model(A,O1,O2).                 a box model exists
%   safe_target_permille(A,O1,O2,T).     target precision, permille
%   safe_threshold_permille(A,O1,O2,T).  boxes scoring >= T are safe
%                                        (absent: no box reached the target)
%   safe_limit(A,O1,O2,P,Lo,Hi).         the step-2 limits, integers
%   box(A,O1,O2,B,P,Lo,Hi).              box B holds Lo <= V <= Hi for P
%                                        (a parameter, or a touchdown
%                                        feature of touchdown.lp)
%   safe_touchdown/5, safe_feature_limit/6   see touchdown.lp
%   box_score(A,O1,O2,B,S,K,N).          K of N training instances in box B
%                                        were desired; S = floor(1000 x
%                                        Wilson 95 % lower bound of K/N)
%   Certified results (`qsrsim run`, `qsrsim certify`) instead of a threshold:
%   safe_certified(A,O1,O2,K,D,S,L,T).   the first K boxes of the candidate
%                                        region are certified: D releases
%                                        drawn inside them, S desired, exact
%                                        one-sided lower bound L permille,
%                                        T-th certification of the region
%   box_rank(A,O1,O2,B,R).               box B is R-th in the candidate region
%   box_certification(A,O1,O2,B,D,S).    D certification releases fell in
%                                        box B, S of them landed desired
%   Optional, a search tree over the boxes (written by qsrsim since issue
%   21; without it every candidate is compared with every box):
%   box_split(A,O1,O2,N,F,C,L,R).        at node N (the root is 1) values
%                                        V <= C of feature F go on to node
%                                        L > N, the others to node R > N
%   box_bucket(A,O1,O2,N,B).             leaf N lists box B
% The boxes are the leaves of a decision tree clipped to the limits: they
% tile the limits, so a state inside the limits lies in exactly one box.
% =====================================================================

#defined safe_model/3.
#defined safe_target_permille/4.
#defined safe_threshold_permille/4.
#defined safe_limit/6.
#defined box/7.
#defined box_score/7.
#defined safe_certified/8.
#defined box_rank/5.
#defined box_certification/6.
#defined safe_feature_limit/6.
#defined box_split/8.
#defined box_bucket/5.

%*! certified_model(A,O1,O2)
The results of A, O1, O2 were certified inside a candidate region: the
certified prefix decides, not a score threshold.
*%
certified_model(A,O1,O2) :- safe_certified(A,O1,O2,_,_,_,_,_).

%*! certified_box(A,O1,O2,B)
Box B lies in the certified prefix of the candidate region.
*%
certified_box(A,O1,O2,B) :- box_rank(A,O1,O2,B,R), safe_certified(A,O1,O2,K,_,_,_,_),
                            1 <= R, R <= K.

%*! safe_box(A,O1,O2,B)
Releases in box B are safe: B is certified, or (results without a
certification) it scores at least the calibrated threshold.
*%
safe_box(A,O1,O2,B) :- certified_box(A,O1,O2,B).
safe_box(A,O1,O2,B) :- box_score(A,O1,O2,B,S,_,_), not certified_model(A,O1,O2),
                       safe_threshold_permille(A,O1,O2,T), S >= T.

%*! outside_limits(K,A,O1,O2,P)
The value of P in candidate K lies outside the step-2 limits.
*%
outside_limits(K,A,O1,O2,P) :- value(K,A,O1,O2,P,V), safe_limit(A,O1,O2,P,Lo,_), V < Lo.
outside_limits(K,A,O1,O2,P) :- value(K,A,O1,O2,P,V), safe_limit(A,O1,O2,P,_,Hi), V > Hi.

%*! feature_range(A,O1,O2,F,Lo,Hi)
The range of feature F: the step-2 limits of a parameter, or the range
of a touchdown feature.
*%
feature_range(A,O1,O2,P,Lo,Hi) :- safe_limit(A,O1,O2,P,Lo,Hi).
feature_range(A,O1,O2,F,Lo,Hi) :- safe_feature_limit(A,O1,O2,F,Lo,Hi).

%*! tight_lo(A,O1,O2,B,F,Lo)
Box B's lower end Lo for feature F cuts into F's range, or F has no range.
A box clipped to the limits leaves most features at their range: such an
end can only exclude a value outside the range, so it is compared with
those values only (see outside_box), which keeps the grounding to the
cuts the boxes make.
*%
tight_lo(A,O1,O2,B,P,Lo) :- box(A,O1,O2,B,P,Lo,_), feature_range(A,O1,O2,P,L,_), Lo > L.
tight_lo(A,O1,O2,B,P,Lo) :- box(A,O1,O2,B,P,Lo,_), not feature_range(A,O1,O2,P,_,_).

%*! tight_hi(A,O1,O2,B,F,Hi)
Box B's upper end Hi for feature F cuts into F's range, or F has no range.
*%
tight_hi(A,O1,O2,B,P,Hi) :- box(A,O1,O2,B,P,_,Hi), feature_range(A,O1,O2,P,_,H), Hi < H.
tight_hi(A,O1,O2,B,P,Hi) :- box(A,O1,O2,B,P,_,Hi), not feature_range(A,O1,O2,P,_,_).

%*! below_range(K,A,O1,O2,F,V)
Candidate K's value V of feature F lies below F's range.
*%
below_range(K,A,O1,O2,P,V) :- feature_value(K,A,O1,O2,P,V), feature_range(A,O1,O2,P,L,_), V < L.

%*! above_range(K,A,O1,O2,F,V)
Candidate K's value V of feature F lies above F's range.
*%
above_range(K,A,O1,O2,P,V) :- feature_value(K,A,O1,O2,P,V), feature_range(A,O1,O2,P,_,H), V > H.

% --------------------------- the search tree ---------------------------
% The tree only narrows which boxes a candidate is compared with; whether
% it lies in a box is still decided by the box's own ends (outside_box).
% The tree is used only when it is sound: every box reaches each leaf
% whose cell it meets and is listed there (index_gap otherwise).

%*! box_indexed(A,O1,O2)
The results of A, O1, O2 give a search tree over their boxes.
*%
box_indexed(A,O1,O2) :- box_split(A,O1,O2,_,_,_,_,_).
box_indexed(A,O1,O2) :- box_bucket(A,O1,O2,_,_).

%*! index_split(A,O1,O2,N)
Node N of the search tree splits (it is not a leaf).
*%
index_split(A,O1,O2,N) :- box_split(A,O1,O2,N,_,_,_,_).

%*! box_bounds(A,O1,O2,B,F)
Box B bounds feature F.
*%
box_bounds(A,O1,O2,B,F) :- box(A,O1,O2,B,F,_,_).

%*! box_at(A,O1,O2,B,N)
Box B meets the cell of node N: it has a value on N's side of every cut
above N (a feature B does not bound, or bounds by an empty interval,
goes both ways: a candidate without a value of it may still lie in B).
*%
box_at(A,O1,O2,B,1) :- box_score(A,O1,O2,B,_,_,_), box_indexed(A,O1,O2).
box_at(A,O1,O2,B,L) :- box_at(A,O1,O2,B,N), box_split(A,O1,O2,N,F,C,L,_),
                       box(A,O1,O2,B,F,Lo,_), Lo <= C.
box_at(A,O1,O2,B,R) :- box_at(A,O1,O2,B,N), box_split(A,O1,O2,N,F,C,_,R),
                       box(A,O1,O2,B,F,_,Hi), Hi > C.
box_at(A,O1,O2,B,L) :- box_at(A,O1,O2,B,N), box_split(A,O1,O2,N,F,_,L,_),
                       box(A,O1,O2,B,F,Lo,Hi), Lo > Hi.
box_at(A,O1,O2,B,R) :- box_at(A,O1,O2,B,N), box_split(A,O1,O2,N,F,_,_,R),
                       box(A,O1,O2,B,F,Lo,Hi), Lo > Hi.
box_at(A,O1,O2,B,L) :- box_at(A,O1,O2,B,N), box_split(A,O1,O2,N,F,_,L,_),
                       not box_bounds(A,O1,O2,B,F).
box_at(A,O1,O2,B,R) :- box_at(A,O1,O2,B,N), box_split(A,O1,O2,N,F,_,_,R),
                       not box_bounds(A,O1,O2,B,F).

%*! index_gap(A,O1,O2)
The search tree is unsound and is not used: a box meets a leaf that does
not list it, or a child is not numbered above its parent (a cycle).
*%
index_gap(A,O1,O2) :- box_at(A,O1,O2,B,N), not index_split(A,O1,O2,N),
                      not box_bucket(A,O1,O2,N,B).
index_gap(A,O1,O2) :- box_split(A,O1,O2,N,_,_,L,_), L <= N.
index_gap(A,O1,O2) :- box_split(A,O1,O2,N,_,_,_,R), R <= N.

%*! use_index(A,O1,O2)
Candidates for A, O1, O2 go down the search tree.
*%
use_index(A,O1,O2) :- box_indexed(A,O1,O2), not index_gap(A,O1,O2).

%*! has_feature(K,A,O1,O2,F)
Candidate K has a value of feature F.
*%
has_feature(K,A,O1,O2,F) :- feature_value(K,A,O1,O2,F,_).

%*! reach(K,A,O1,O2,N)
Candidate K's descent passes node N (down both sides of a cut on a
feature K has no value of).
*%
reach(K,A,O1,O2,1) :- candidate(K,A,O1,O2), use_index(A,O1,O2).
reach(K,A,O1,O2,L) :- reach(K,A,O1,O2,N), box_split(A,O1,O2,N,F,C,L,_),
                      feature_value(K,A,O1,O2,F,V), V <= C.
reach(K,A,O1,O2,R) :- reach(K,A,O1,O2,N), box_split(A,O1,O2,N,F,C,_,R),
                      feature_value(K,A,O1,O2,F,V), V > C.
reach(K,A,O1,O2,L) :- reach(K,A,O1,O2,N), box_split(A,O1,O2,N,F,_,L,_),
                      not has_feature(K,A,O1,O2,F).
reach(K,A,O1,O2,R) :- reach(K,A,O1,O2,N), box_split(A,O1,O2,N,F,_,_,R),
                      not has_feature(K,A,O1,O2,F).

%*! box_candidate(K,A,O1,O2,B)
Candidate K is compared with box B: a box of the leaf its descent ends
in, or (no sound search tree) every box.
*%
box_candidate(K,A,O1,O2,B) :- reach(K,A,O1,O2,N), box_bucket(A,O1,O2,N,B),
                              box_score(A,O1,O2,B,_,_,_).
box_candidate(K,A,O1,O2,B) :- candidate(K,A,O1,O2), box_score(A,O1,O2,B,_,_,_),
                              not use_index(A,O1,O2).

% --------------------------- membership -------------------------------

%*! outside_box(K,A,O1,O2,B)
Candidate K lies outside box B (some value of a feature is outside B's
interval for it), for the boxes K is compared with.  The same as
comparing every value with every end: an end that is not tight lies at
or beyond the range, so only a value beyond the range can fall outside
it.
*%
outside_box(K,A,O1,O2,B) :- box_candidate(K,A,O1,O2,B), tight_lo(A,O1,O2,B,P,Lo),
                            feature_value(K,A,O1,O2,P,V), V < Lo.
outside_box(K,A,O1,O2,B) :- box_candidate(K,A,O1,O2,B), tight_hi(A,O1,O2,B,P,Hi),
                            feature_value(K,A,O1,O2,P,V), V > Hi.
outside_box(K,A,O1,O2,B) :- box_candidate(K,A,O1,O2,B), below_range(K,A,O1,O2,P,V),
                            box(A,O1,O2,B,P,Lo,_), V < Lo.
outside_box(K,A,O1,O2,B) :- box_candidate(K,A,O1,O2,B), above_range(K,A,O1,O2,P,V),
                            box(A,O1,O2,B,P,_,Hi), V > Hi.

%*! in_box(K,A,O1,O2,B)
Candidate K lies in box B.
*%
in_box(K,A,O1,O2,B) :- box_candidate(K,A,O1,O2,B), not outside_box(K,A,O1,O2,B).

%*! safe_rule(K,A,O1,O2)
The default rule holds: candidate K is well formed and lies in a safe box
(so inside the limits).
*%
safe_rule(K,A,O1,O2) :- in_box(K,A,O1,O2,B), safe_box(A,O1,O2,B),
                        not malformed(K,A,O1,O2).

%*! in_unsafe_box(K,A,O1,O2,B,S)
Why not: candidate K lies in box B, whose score S (permille) is below the
threshold.
*%
in_unsafe_box(K,A,O1,O2,B,S) :- in_box(K,A,O1,O2,B), box_score(A,O1,O2,B,S,_,_),
                                not safe_box(A,O1,O2,B).

%*! no_safe_model(A,O1,O2)
Results for A, O1, O2 without a box model or without any safe box (no
threshold reached the target): the default rule allows nothing.
*%
no_safe_model(A,O1,O2) :- nbins_model(A,O1,O2), not safe_model(A,O1,O2).
no_safe_model(A,O1,O2) :- safe_model(A,O1,O2), not safe_threshold_permille(A,O1,O2,_),
                          not certified_model(A,O1,O2).
no_safe_model(A,O1,O2) :- safe_certified(A,O1,O2,0,_,_,_,_).

%*! admitted_by(K,A,O1,O2,B,D,F)
Candidate K is allowed by certified box B, in which D certification
releases fell and F of them did not land desired.
*%
admitted_by(K,A,O1,O2,B,D,D-S) :- safe_rule(K,A,O1,O2), in_box(K,A,O1,O2,B),
                                  certified_box(A,O1,O2,B),
                                  box_certification(A,O1,O2,B,D,S).
