% =====================================================================
% show/bounds.lp -- the limits with their reasons, read by
% qsrsim.sample.limits.compute_limits; loaded with the description files,
% limits.lp and show.lp.
% =====================================================================

% bound(P,Lo,Hi,Why) of limits.lp: the S_init predicate Why bounds
% parameter P to Lo..Hi
#show bound/4.
% the lowest point's band and the outline x, y keep to (limits.lp)
#show lowest_limit/2.
#show xy_outline/2.
#show xy_interior/2.
