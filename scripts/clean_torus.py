#!/usr/bin/env python3
"""A clean dense cloud and its error against the analytic surface (docs/changelog.md, "Clean dense clouds").

  clean_torus.py make OUT.pcd [SEED]   a solid torus (R 15, r 5 mm) filled on a 0.5 mm lattice, 0.1 mm Gaussian jitter
  clean_torus.py corrupt OUT.pcd [SEED]  the same, corrupted as a sweep is: two missing 1.5 mm slabs (lost frames),
                                       20 dropout holes (balls of 1.5 mm radius), 1 % speckle (uniform in the box)
  clean_torus.py boundary OUT.pcd [SEED] the clean cloud's outer layer only (lattice points missing a face neighbour)
  clean_torus.py error MESH.ply        the mesh's |d| to the analytic torus: mean over the vertices and over 2e5
                                       area-uniform surface samples, the signed mean (+ outside), area against 4*pi^2*R*r

SHAPE=capsule in the environment makes and judges a held-out shape instead: a capsule (a 24 mm segment on the x axis,
radius 6 mm), for a check that what helps the torus is not the torus's.

Needs numpy (/usr/bin/python3 on Debian 12 with python3-numpy). Then, e.g.:
  pcl_neural_surface torus.pcd torus.ply -iterations 1500 -resolution 128 && clean_torus.py error torus.ply
"""
import os
import sys

import numpy as np

R, r, H, JITTER = 15.0, 5.0, 0.5, 0.1
CAPSULE = os.environ.get("SHAPE", "torus") == "capsule"
HALF, RC = 12.0, 6.0  # the capsule's half length and radius


def make(path, seed, corrupt, boundary=False):
    rng = np.random.default_rng(seed)
    g = np.arange(-21, 21 + 1e-9, H)
    side = np.arange(-7, 7 + 1e-9, H) if CAPSULE else g
    x, y, z = np.meshgrid(g, side, np.arange(-7, 7 + 1e-9, H) if CAPSULE else np.arange(-6, 6 + 1e-9, H), indexing="ij")
    p = np.stack([x.ravel(), y.ravel(), z.ravel()], 1)
    inside = distance(p) <= 0
    if boundary:
        occ = np.pad(inside.reshape(x.shape), 1)
        faces = sum(np.roll(occ, s, a)[1:-1, 1:-1, 1:-1] for a in range(3) for s in (1, -1)).ravel()
        inside &= faces < 6
    p = p[inside]
    p = p + rng.normal(0, JITTER, p.shape)
    if corrupt:
        keep = (np.abs(p[:, 0] - 4) > 0.75) & (np.abs(p[:, 1] + 9) > 0.75)  # two lost frames' slabs
        for c in p[rng.choice(len(p), 20, replace=False)]:  # dropout
            keep &= np.linalg.norm(p - c, axis=1) > 1.5
        lo, hi = p.min(0), p.max(0)
        p = np.concatenate([p[keep], lo + (hi - lo) * rng.random((int(0.01 * keep.sum()), 3))])
    with open(path, "w") as f:
        f.write("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                "WIDTH %d\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA ascii\n" % (len(p), len(p)))
        np.savetxt(f, p, fmt="%.5f")
    print("%s: %d points" % (path, len(p)))


def distance(p):
    if CAPSULE:
        return np.sqrt((np.abs(p[:, 0]) - np.minimum(np.abs(p[:, 0]), HALF)) ** 2 + p[:, 1] ** 2 + p[:, 2] ** 2) - RC
    return np.sqrt((np.hypot(p[:, 0], p[:, 1]) - R) ** 2 + p[:, 2] ** 2) - r


def read_ply(path):
    try:
        f = open(path, "rb")
    except OSError as e:
        sys.exit("%s: cannot be read (%s)" % (path, e.strerror))
    with f:
        header = []
        while True:
            line = f.readline()
            if not line:
                sys.exit("%s: not a PLY file (no end_header)" % path)
            header.append(line.decode("ascii", "replace").strip())
            if header[-1] == "end_header":
                break
        nv = int(next(l for l in header if l.startswith("element vertex")).split()[2])
        nf = int(next(l for l in header if l.startswith("element face")).split()[2])
        props = [l for l in header if l.startswith("property") and "list" not in l]
        if any("binary_little_endian" in l for l in header):
            vb, fb = f.read(nv * 4 * len(props)), f.read(nf * 13)
            if len(vb) < nv * 4 * len(props) or len(fb) < nf * 13:
                sys.exit("%s: truncated (the header declares %d vertices and %d faces)" % (path, nv, nf))
            v = np.frombuffer(vb, dtype="<f4").reshape(nv, len(props))[:, :3]
            faces = np.frombuffer(fb, dtype=np.dtype([("n", "u1"), ("i", "<i4", 3)]))["i"]
        elif any("ascii" in l for l in header):
            v = np.loadtxt(f, max_rows=nv)[:, :3]
            faces = np.loadtxt(f, max_rows=nf, dtype=int)[:, 1:4]
        else:
            sys.exit("%s: only float binary little-endian or ASCII PLY triangle meshes are read" % path)
    return v.astype(float), faces


def error(path):
    v, f = read_ply(path)
    a = 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
    rng = np.random.default_rng(0)
    t = rng.choice(len(f), 200000, p=a / a.sum())
    u = rng.random((200000, 2))
    flip = u.sum(1) > 1
    u[flip] = 1 - u[flip]
    s = v[f[t, 0]] + u[:, :1] * (v[f[t, 1]] - v[f[t, 0]]) + u[:, 1:] * (v[f[t, 2]] - v[f[t, 0]])
    d = distance(s)
    print("%s: mean |d| %.4f mm (vertices) %.4f mm (area samples), signed mean %+.4f mm, max %.3f mm, "
          "area %.0f mm^2 (truth %.0f)" % (path, np.abs(distance(v)).mean(), np.abs(d).mean(), d.mean(),
                                           np.abs(distance(v)).max(), a.sum(),
                                           4 * np.pi * RC * (HALF + RC) if CAPSULE else 4 * np.pi ** 2 * R * r))


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] in ("make", "corrupt", "boundary"):
        make(sys.argv[2], int(sys.argv[3]) if len(sys.argv) > 3 else 0, sys.argv[1] == "corrupt",
             sys.argv[1] == "boundary")
    elif len(sys.argv) == 3 and sys.argv[1] == "error":
        error(sys.argv[2])
    else:
        sys.exit(__doc__)
