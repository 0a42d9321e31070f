% =====================================================================
% params.lp -- the twelve release parameters (Delta of the paper).
% Order, names and integer units are fixed (DESIGN.md section 2); every
% dataset column, ASP parameter name and CLI flag uses them.
% =====================================================================

%*! param(P,K,Unit,Aspect)
Release parameter P is the K-th (1..12), measured in Unit in ASP facts,
and belongs to aspect Aspect of Table I of the paper (p1 x,y,z;
p3 roll,pitch,yaw; p4 vx,vy,vz; p5 wx,wy,wz).
*%
param(x,1,mm,p1).       param(y,2,mm,p1).       param(z,3,mm,p1).
param(roll,4,mrad,p3).  param(pitch,5,mrad,p3). param(yaw,6,mrad,p3).
param(vx,7,mm_s,p4).    param(vy,8,mm_s,p4).    param(vz,9,mm_s,p4).
param(wx,10,mrad_s,p5). param(wy,11,mrad_s,p5). param(wz,12,mrad_s,p5).

%*! param(P)
P is a release parameter.
*%
param(P) :- param(P,_,_,_).
