% =====================================================================
% show.lp -- the output interface of logic/ (DESIGN.md section 4, 5).
% The only file with #show; load it with the description files, and
% with labels.lp or limits.lp.  vocabulary/4 is not shown (qsrsim reads
% it from the model's atoms).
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
