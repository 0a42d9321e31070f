% =====================================================================
% direction.lp -- aspect P2: cardinal direction of object1 relative to
% object2 (world x is east, world y is north).
%
% Input: object2/2, surface_extent/5 (schema.lp), origin_xy/4 of
% state_input.lp (a full-form state) or measured/23 (a compact one).
%
% Object1's origin X,Y is placed in one tile of the 3 x 3 grid that
% object2's surface extent Xmin..Xmax, Ymin..Ymax cuts out of the plane:
% west X < Xmin, east X > Xmax, else the middle column; south Y < Ymin,
% north Y > Ymax, else the middle row.  Values exactly on an edge of the
% extent fall in the middle band.  The nine tiles are the nine
% predicates, so exactly one holds(S,p2,_) per state.
% =====================================================================

%*! column_range(O2,C,Lo,Hi)
Object1's x lies in column C (west, mid, east) of object2's grid when
Lo <= x <= Hi (#inf/#sup: unbounded): west x < Xmin, mid Xmin..Xmax,
east x >= Xmin and x > Xmax.  Computed once per scene.
*%
column_range(O2,west,#inf,Xmin-1) :- object2(O2,_),
    surface_extent(O2,Xmin,_,_,_).
column_range(O2,mid,Xmin,Xmax) :- object2(O2,_),
    surface_extent(O2,Xmin,Xmax,_,_).
column_range(O2,east,Xmax+1,#sup) :- object2(O2,_),
    surface_extent(O2,Xmin,Xmax,_,_), Xmin <= Xmax + 1.
column_range(O2,east,Xmin,#sup) :- object2(O2,_),
    surface_extent(O2,Xmin,Xmax,_,_), Xmin > Xmax + 1.

%*! row_range(O2,R,Lo,Hi)
Object1's y lies in row R (south, mid, north) of object2's grid when
Lo <= y <= Hi: south y < Ymin, mid Ymin..Ymax, north y >= Ymin and
y > Ymax.  Computed once per scene.
*%
row_range(O2,south,#inf,Ymin-1) :- object2(O2,_),
    surface_extent(O2,_,_,Ymin,_).
row_range(O2,mid,Ymin,Ymax) :- object2(O2,_),
    surface_extent(O2,_,_,Ymin,Ymax).
row_range(O2,north,Ymax+1,#sup) :- object2(O2,_),
    surface_extent(O2,_,_,Ymin,Ymax), Ymin <= Ymax + 1.
row_range(O2,north,Ymin,#sup) :- object2(O2,_),
    surface_extent(O2,_,_,Ymin,Ymax), Ymin > Ymax + 1.

%*! tile(S,O1,O2,C,R)
Object1 lies in column C and row R of object2's direction grid.
*%
tile(S,O1,O2,C,R) :- origin_xy(S,O1,X,Y),
    column_range(O2,C,X1,X2), X1 <= X, X <= X2,
    row_range(O2,R,Y1,Y2), Y1 <= Y, Y <= Y2.
% the compact form, read without the origin_xy/4 atom (state_input.lp)
tile(S,O1,O2,C,R) :- object1(O1),
    measured(S,X,Y,Q3,Q4,Q5,Q6,Q7,Q8,Q9,Q10,Q11,Q12,Q13,Q14,Q15,Q16,Q17,Q18,Q19,Q20,Q21,Q22),
    column_range(O2,C,X1,X2), X1 <= X, X <= X2,
    row_range(O2,R,Y1,Y2), Y1 <= Y, Y <= Y2.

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
