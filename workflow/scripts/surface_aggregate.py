#!/usr/bin/env python3
"""The surface-scan cells → one CSV row per cell and a Markdown table per density: for each shape, noise and method
the exact CD-L1 (AAD: point-to-triangle distances both ways) mean ± sd over the sampling seeds (worst seed), HD95, the runs with the truth's pieces and genus (closed
scans; open for one-sided ones), wall seconds and peak MiB; the default's CD-L1 over Poisson-with-true-normals'.

  surface_aggregate.py OUT.csv OUT.md --methods a,b,... -- CELL.json ...
"""
import argparse, collections, csv, json, math, os, re, statistics

ap = argparse.ArgumentParser()
ap.add_argument("csv"); ap.add_argument("md"); ap.add_argument("--methods", required=True)
ap.add_argument("cells", nargs="+")
a = ap.parse_args()
methods = a.methods.split(",")
rows = []
for path in a.cells:
    c = json.load(open(path))
    cloud = os.path.basename(os.path.dirname(path))
    m = re.match(r"(.+?)_(p(\d+)|view)_n([0-9.]+)_s(\d+)$", cloud)
    c.update(shape=m.group(1), points=m.group(3) or "view", noise=float(m.group(4)), sample_seed=int(m.group(5)),
             label=os.path.basename(path)[:-5])
    rows.append(c)
keys = ["shape", "points", "noise", "sample_seed", "label", "aad", "cd_l1", "hd95", "accuracy_exact",
        "completeness_exact", "accuracy", "completeness", "completeness_seen", "aad_seen", "hd95_seen", "components", "genus", "watertight", "truth_components", "truth_genus",
        "wall_s", "peak_mib", "cloud_kind", "normals", "faces_trimmed", "failed"]
with open(a.csv + ".partial", "w", newline="") as f:
    w = csv.DictWriter(f, keys, extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
os.replace(a.csv + ".partial", a.csv)

groups = collections.defaultdict(list)
for r in rows:
    groups[(r["points"], r["shape"], r["noise"], r["label"])].append(r)


def cell_text(rs, view):
    ok = [r for r in rs if "failed" not in r]
    if not ok:
        return "failed: " + rs[0].get("failed", "?").replace("|", "\\|")  # a tool's message may hold a table's bar
    cd = [r["aad_seen" if view else "aad"] for r in ok]
    sd = statistics.stdev(cd) if len(cd) > 1 else 0.0
    if view:  # open, the part seen
        topo = "%d/%d open" % (sum(not r["watertight"] for r in ok), len(ok))
    else:
        topo = "%d/%d" % (sum(r["components"] == r["truth_components"] and r["genus"] == r["truth_genus"] and
                              r["watertight"] for r in ok), len(ok))
        pieces = sorted({r["components"] for r in ok})
        topo += " (pieces %s)" % ",".join(map(str, pieces))
    fails = len(rs) - len(ok)
    return "%.3f ± %.3f (%.3f) / %.3f / %s / %.1f s / %.0f MiB%s" % (
        statistics.mean(cd), sd, max(cd), statistics.mean(r["hd95_seen" if view else "hd95"] for r in ok), topo,
        statistics.mean(r["wall_s"] for r in ok), max(r["peak_mib"] for r in ok), " / %d failed" % fails if fails else "")


def mean_cd(rs, view):
    ok = [r["aad_seen" if view else "aad"] for r in rs if "failed" not in r]
    return statistics.mean(ok) if ok else math.nan


lines = ["# Surface scans: CD-L1 mm, exact (point to triangle, both directions), mean ± sd over sampling seeds (worst) / "
         "HD95 mm (of samples) / runs with the truth's pieces and genus, closed (one-sided scans: runs open; completeness "
         "and HD95 against the part seen) / wall / peak memory", ""]
for points in sorted({r["points"] for r in rows}, key=lambda p: (p == "view", int(p) if p != "view" else 0)):
    present = [m for m in methods if any(k[0] == points and k[3] == m for k in groups)]
    lines += ["## %s" % ("one-sided scans" if points == "view" else "%s points" % points), "",
              "| shape | noise mm | " + " | ".join(present) + " | default / poisson_true |",
              "|---|---|" + "---|" * (len(present) + 1)]
    for shape in sorted({k[1] for k in groups if k[0] == points}):
        for noise in sorted({k[2] for k in groups if k[0] == points and k[1] == shape}):
            g = lambda m: groups.get((points, shape, noise, m), [])
            ratio = mean_cd(g("default"), points == "view") / mean_cd(g("poisson_true"), points == "view") \
                if g("default") and g("poisson_true") else math.nan
            lines.append("| %s | %g | " % (shape, noise) +
                         " | ".join(cell_text(g(m), points == "view") if g(m) else "" for m in present) +
                         " | %.2f |" % ratio)
    lines.append("")
with open(a.md + ".partial", "w") as f:
    f.write("\n".join(lines))
os.replace(a.md + ".partial", a.md)
