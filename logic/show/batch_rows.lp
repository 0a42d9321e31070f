% =====================================================================
% show/batch_rows.lp -- the output of one labelled batch, read by
% qsrsim.sample.label.label_batch; loaded instead of show.lp with the
% description files and labels.lp.
%
% Python pays a few clingo API calls per shown term, so the common case
% is one term per instance: (I, (L, P1, P2, P3, P4, P5), M) when final(I)
% holds one predicate in each aspect, M its start_match (start.lp), or
% none when its start is not given; the row term is shared by every
% instance with the same outcome and decoded once.  Any other final
% state (an aspect not described, several predicates in one aspect) is
% shown as its label (I, L, 0), its holds/3 atoms (I, A, P) and its
% start (I, start, M).
% =====================================================================

%*! batch_row(I,R)
Row R = (L,P1,P2,P3,P4,P5) of instance I: its label and the predicate of
each aspect of final(I).
*%
batch_row(I,(L,P1,P2,P3,P4,P5)) :- label(I,L), holds(final(I),p1,P1),
    holds(final(I),p2,P2), holds(final(I),p3,P3), holds(final(I),p4,P4),
    holds(final(I),p5,P5).

%*! batch_rowed(I)
Instance I has at least one batch_row/2.
*%
batch_rowed(I) :- batch_row(I,_).

#show.
#show (I,R,M) : batch_row(I,R), start_match(I,M).
#show (I,R,none) : batch_row(I,R), not state_given(initial(I)).
#show (I,L,0) : label(I,L), not batch_rowed(I).
#show (I,A,P) : holds(final(I),A,P), not batch_rowed(I).
% whether instance I's start matches S_init (start.lp), 1 or 0
#show (I,start,M) : start_match(I,M), not batch_rowed(I).
