#!/usr/bin/env python3
"""Area-uniform samples of a closed mesh (binary little-endian PLY: float x y z, uchar/int faces, as the simulator's
*_truth.ply) with Gaussian noise per axis: a surface scan with a known truth.

  python3 scripts/sample_surface.py MESH.ply N NOISE_MM OUT.xyz [SEED] [n] [--view Z] [--view_mesh SEEN.ply]

n: also write each point's true normal (its face's). --view Z: a one-sided scan, seen from +z: only the points whose
face normal has z > Z (of the N drawn). --view_mesh: the faces seen that way, as a PLY (the truth of the part seen).
"""
import argparse, bisect, math, random, struct

ap = argparse.ArgumentParser()
ap.add_argument("mesh"); ap.add_argument("n", type=int); ap.add_argument("noise", type=float); ap.add_argument("out")
ap.add_argument("seed", type=int, nargs="?", default=1); ap.add_argument("normals", nargs="?", default="")
ap.add_argument("--view", type=float, default=None); ap.add_argument("--view_mesh", default="")
a = ap.parse_args()

d = open(a.mesh, 'rb').read(); i = d.index(b'end_header\n') + 11; h = d[:i].decode().split('\n')
vline = [l for l in h if l.startswith('element vertex')][0]
nv = int(vline.split()[2]); nf = int([l for l in h if l.startswith('element face')][0].split()[2])
vp = []
for l in h[h.index(vline) + 1:]:
    if not l.startswith('property'):
        break
    vp.append(l)
stride = 4 * len(vp)
V = [struct.unpack_from('<3f', d, i + k * stride) for k in range(nv)]
o = i + nv * stride; F = []
for k in range(nf):
    c = d[o]; F.append(struct.unpack_from('<%di' % c, d, o + 1)); o += 1 + 4 * c


def cross(f):
    a_, b, c = [V[j] for j in f]; u = [b[t] - a_[t] for t in range(3)]; v = [c[t] - a_[t] for t in range(3)]
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


N = []
for f in F:
    x = cross(f); L = math.sqrt(sum(t * t for t in x)); N.append((L, tuple(t / (L or 1) for t in x)))
cum = []; s = 0
for L, _ in N:
    s += 0.5 * L; cum.append(s)
random.seed(a.seed)
with open(a.out, 'w') as fo:
    for _ in range(a.n):
        k = min(len(F) - 1, bisect.bisect_left(cum, random.random() * s)); r1, r2 = random.random(), random.random()
        if r1 + r2 > 1:
            r1, r2 = 1 - r1, 1 - r2
        a_, b, c = [V[j] for j in F[k]]
        p = [a_[t] + r1 * (b[t] - a_[t]) + r2 * (c[t] - a_[t]) + random.gauss(0, a.noise) for t in range(3)]
        nrm = N[k][1]
        if a.view is not None and nrm[2] <= a.view:
            continue
        if a.normals:
            fo.write('%.5f %.5f %.5f %.6f %.6f %.6f\n' % (tuple(p) + nrm))
        else:
            fo.write('%.5f %.5f %.5f\n' % tuple(p))
if a.view_mesh:
    seen = [f for f, (L, nrm) in zip(F, N) if nrm[2] > (a.view if a.view is not None else -2)]
    with open(a.view_mesh, 'w') as fo:
        fo.write('ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n'
                 'element face %d\nproperty list uchar int vertex_indices\nend_header\n' % (nv, len(seen)))
        fo.writelines('%.6f %.6f %.6f\n' % v for v in V)
        fo.writelines('3 %d %d %d\n' % f for f in seen)
