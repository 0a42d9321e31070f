% =====================================================================
% direction.lp -- aspect P2: cardinal direction of object1 relative to
% object2 (world x is east, world y is north).
%
% Input (schema.lp): state/1, object1/1, object2/2, position/5,
% surface_extent/5.
%
% Object1's origin X,Y is placed in one tile of the 3 x 3 grid that
% object2's surface extent Xmin..Xmax, Ymin..Ymax cuts out of the plane:
% west X < Xmin, east X > Xmax, else the middle column; south Y < Ymin,
% north Y > Ymax, else the middle row.  Values exactly on an edge of the
% extent fall in the middle band.  The nine tiles are the nine
% predicates, so exactly one holds(S,p2,_) per state.
% =====================================================================

%*! column(S,O1,O2,C)
Column C (west, mid, east) of object1's x relative to object2's extent.
*%
column(S,O1,O2,west) :- state(S), position(S,O1,X,_,_), object1(O1),
    surface_extent(O2,Xmin,_,_,_), X < Xmin.
column(S,O1,O2,east) :- state(S), position(S,O1,X,_,_), object1(O1),
    surface_extent(O2,Xmin,Xmax,_,_), X >= Xmin, X > Xmax.
column(S,O1,O2,mid) :- state(S), position(S,O1,X,_,_), object1(O1),
    surface_extent(O2,Xmin,Xmax,_,_), X >= Xmin, X <= Xmax.

%*! row(S,O1,O2,R)
Row R (south, mid, north) of object1's y relative to object2's extent.
*%
row(S,O1,O2,south) :- state(S), position(S,O1,_,Y,_), object1(O1),
    surface_extent(O2,_,_,Ymin,_), Y < Ymin.
row(S,O1,O2,north) :- state(S), position(S,O1,_,Y,_), object1(O1),
    surface_extent(O2,_,_,Ymin,Ymax), Y >= Ymin, Y > Ymax.
row(S,O1,O2,mid) :- state(S), position(S,O1,_,Y,_), object1(O1),
    surface_extent(O2,_,_,Ymin,Ymax), Y >= Ymin, Y <= Ymax.

%*! tile(S,O1,O2,C,R)
Object1 lies in column C and row R of object2's direction grid.
*%
tile(S,O1,O2,C,R) :- column(S,O1,O2,C), row(S,O1,O2,R), object2(O2,_).

%*! holds(S,p2,P)
P is the direction predicate of state S (exactly one per state).
*%
%*! vocabulary(Aspect,Name,Arity,Meaning)
Predicate Name/Arity of aspect Aspect belongs to the description
vocabulary; Meaning says what it means (listed by qsrsim vocabulary).
*%
vocabulary(p2,north_of,2,"object1 is north of object2 (y beyond its extent, x within it)").
holds(S,p2,north_of(O1,O2)) :- tile(S,O1,O2,mid,north).
vocabulary(p2,south_of,2,"object1 is south of object2 (y before its extent, x within it)").
holds(S,p2,south_of(O1,O2)) :- tile(S,O1,O2,mid,south).
vocabulary(p2,east_of,2,"object1 is east of object2 (x beyond its extent, y within it)").
holds(S,p2,east_of(O1,O2)) :- tile(S,O1,O2,east,mid).
vocabulary(p2,west_of,2,"object1 is west of object2 (x before its extent, y within it)").
holds(S,p2,west_of(O1,O2)) :- tile(S,O1,O2,west,mid).
vocabulary(p2,northeast_of,2,"object1 is northeast of object2 (both x and y beyond its extent)").
holds(S,p2,northeast_of(O1,O2)) :- tile(S,O1,O2,east,north).
vocabulary(p2,northwest_of,2,"object1 is northwest of object2 (x before, y beyond its extent)").
holds(S,p2,northwest_of(O1,O2)) :- tile(S,O1,O2,west,north).
vocabulary(p2,southeast_of,2,"object1 is southeast of object2 (x beyond, y before its extent)").
holds(S,p2,southeast_of(O1,O2)) :- tile(S,O1,O2,east,south).
vocabulary(p2,southwest_of,2,"object1 is southwest of object2 (both x and y before its extent)").
holds(S,p2,southwest_of(O1,O2)) :- tile(S,O1,O2,west,south).
vocabulary(p2,central_to,2,"object1's origin is over object2's extent (x and y within it, edges included)").
holds(S,p2,central_to(O1,O2)) :- tile(S,O1,O2,mid,mid).
