% =====================================================================
% show.lp -- the output interface of logic/ (DESIGN.md section 4, 5).
% Load it with the description files, and with labels.lp or limits.lp.
% The other #show directives of logic/ are those of allowed.lp (its own
% interface) and of show/*.lp (what the Python side reads of a batch,
% of the limits' reasons and of the vocabulary).
% =====================================================================
#show holds/3.
#show label/2.
#show label_mismatch/2.
#show limit/3.
#show limit_error/1.
#show start_match/2.
% a program without labels.lp or limits.lp defines none of these
#defined label/2.
#defined label_mismatch/2.
#defined limit/3.
#defined limit_error/1.
#defined start_match/2.
#show kept_broken/2.
