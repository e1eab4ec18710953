#!/usr/bin/env python3
"""Area-uniform samples of a closed mesh (binary little-endian PLY: float x y z, uchar/int faces, as the simulator's
*_truth.ply) with Gaussian noise per axis: a surface scan with a known truth.

  python3 scripts/sample_surface.py MESH.ply N NOISE_MM OUT.xyz [SEED] [n]     (n: also write the faces' normals)
"""
import struct, random, sys, math
path, n, noise, out, seed = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4], int(sys.argv[5]) if len(sys.argv)>5 else 1
d=open(path,'rb').read(); i=d.index(b'end_header\n')+11; h=d[:i].decode().split('\n')
nv=int([l for l in h if l.startswith('element vertex')][0].split()[2]); nf=int([l for l in h if l.startswith('element face')][0].split()[2])
props=[l for l in h if l.startswith('property')]
vp=[l for l in h[h.index([l for l in h if l.startswith('element vertex')][0])+1:] if l.startswith('property')]
vp=vp[:len(vp)-1] if 'list' in vp[-1] else vp
stride=4*len([p for p in vp if 'list' not in p])
V=[struct.unpack_from('<3f',d,i+k*stride) for k in range(nv)]
o=i+nv*stride; F=[]
for k in range(nf):
    c=d[o]; F.append(struct.unpack_from('<%di'%c,d,o+1)); o+=1+4*c
def area(f):
    a,b,c=[V[j] for j in f]; u=[b[t]-a[t] for t in range(3)]; v=[c[t]-a[t] for t in range(3)]
    x=(u[1]*v[2]-u[2]*v[1],u[2]*v[0]-u[0]*v[2],u[0]*v[1]-u[1]*v[0]); return 0.5*math.sqrt(sum(t*t for t in x))
A=[area(f) for f in F]; cum=[]; s=0
for a in A: s+=a; cum.append(s)
random.seed(seed); import bisect
with open(out,'w') as fo:
    for _ in range(n):
        f=F[min(len(F)-1,bisect.bisect_left(cum,random.random()*s))]; r1,r2=random.random(),random.random()
        if r1+r2>1: r1,r2=1-r1,1-r2
        a,b,c=[V[j] for j in f]
        p=[a[t]+r1*(b[t]-a[t])+r2*(c[t]-a[t])+random.gauss(0,noise) for t in range(3)]
        if len(sys.argv)>6:
            u=[b[t]-a[t] for t in range(3)]; v=[c[t]-a[t] for t in range(3)]
            nn=(u[1]*v[2]-u[2]*v[1],u[2]*v[0]-u[0]*v[2],u[0]*v[1]-u[1]*v[0]); L=math.sqrt(sum(t*t for t in nn)) or 1
            fo.write('%.5f %.5f %.5f %.6f %.6f %.6f\n'%(tuple(p)+tuple(t/L for t in nn)))
        else:
            fo.write('%.5f %.5f %.5f\n'%tuple(p))
