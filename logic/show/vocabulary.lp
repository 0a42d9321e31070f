% =====================================================================
% show/vocabulary.lp -- the predicates of the description vocabulary,
% read by qsrsim.describe.vocabulary.load_vocabulary (qsrsim vocabulary);
% loaded with the description files and show.lp.
% =====================================================================

% vocabulary(Aspect,Name,Arity,Meaning) of the aspect files
#show vocabulary/4.
