#!/usr/bin/env python3
"""The cells' JSONs → results.csv (one row per cell) and results.md (per dataset × method: mean ± sd over the learner
seeds, the worst seed in brackets; topology as "right in k of n"; a failed cell is counted and its reason listed),
then the paper's layout (methods as rows, datasets as columns): the main methods, and the ablation methods at the
datasets they ran on.
  aggregate.py results.csv results.md [--main a,b] [--ablation c,d|none] [--] cell.json..."""
import argparse, csv, json, math, os, statistics, sys

ap = argparse.ArgumentParser()
ap.add_argument("out_csv")
ap.add_argument("out_md")
ap.add_argument("--main", default="", help="the main methods in table order (default: every method, sorted)")
ap.add_argument("--ablation", default="none", help="the ablation methods in table order")
ap.add_argument("cells", nargs="*")
args = ap.parse_intermixed_args()
out_csv, out_md, cells = args.out_csv, args.out_md, args.cells
rows = []
for path in cells:
    r = json.load(open(path))
    parts = path.replace("\\", "/").split("/")
    r["dataset"], r["method"] = parts[-3], parts[-2]
    rows.append(r)

keys = ["dataset", "method", "seed", "failed", "cd_l1", "cd_l1_sd", "cd_l2", "hd", "hd95", "aad", "components", "genus",
        "truth_genus", "watertight", "area_error_pct", "volume_error_pct", "dice", "iou", "reconstruction_s", "training_s",
        "wall_s", "peak_mib", "poses_refined", "pose_error_before_mm", "pose_error_after_mm", "refine_s", "flags"]
with open(out_csv + ".partial", "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
    w.writeheader()
    for r in sorted(rows, key=lambda r: (r["dataset"], r["method"], r["seed"])):
        w.writerow(r)


def stat(values, worst=max, digits=3):
    v = [x for x in values if x is not None and not (isinstance(x, float) and math.isnan(x))]
    if not v:
        return "–"
    sd = statistics.stdev(v) if len(v) > 1 else 0.0
    return f"{statistics.mean(v):.{digits}f} ± {sd:.{digits}f} ({worst(v):.{digits}f})"


def right_topology(ok):
    """How many of the cells have the truth's components and genus ("–" without a reference surface)."""
    if any("truth_genus" not in r for r in ok):
        return "–"
    return sum(1 for r in ok if r["components"] == r["truth_components"] and r["genus"] == r["truth_genus"])


groups = {}
for r in rows:
    groups.setdefault((r["dataset"], r["method"]), []).append(r)
lines = ["| dataset | method | CD-L1 mm | HD mm | HD95 mm | AAD mm | right topology | components | genus (truth) | "
         "volume error % | area error % | Dice | reconstruction s | peak MiB |", "|" + "---|" * 14]
failures = []
for (ds, m), rs in sorted(groups.items()):
    ok = [r for r in rs if "failed" not in r]
    failures += [f"- {ds} / {m} / seed {r['seed']}: {r['failed']}" for r in rs if "failed" in r]
    failed = len(rs) - len(ok)
    note = f" ({failed} of {len(rs)} failed)" if failed else ""
    if not ok:
        lines.append(f"| {ds} | {m} | failed |" + " |" * 12)
        continue
    g = lambda k: [r.get(k) for r in ok]
    lines.append(f"| {ds} | {m} | {stat(g('cd_l1'))}{note} | {stat(g('hd'))} | {stat(g('hd95'))} | {stat(g('aad'))} | "
                 f"{right_topology(ok)} of {len(ok)} | {stat(g('components'), digits=1)} | {stat(g('genus'), digits=1)} "
                 f"({ok[0].get('truth_genus', '–')}) | {stat(g('volume_error_pct'), worst=lambda v: max(v, key=abs), digits=1)} | "
                 f"{stat(g('area_error_pct'), worst=lambda v: max(v, key=abs), digits=1)} | "
                 f"{stat(g('dice'), worst=min)} | {stat(g('reconstruction_s'), digits=1)} | {stat(g('peak_mib'), digits=0)} |")


def pivot(title, methods, value, column_methods=None):
    """Methods as rows, the datasets any of `column_methods` (default: `methods`) ran on as columns (the paper's
    Tables I and III)."""
    methods = [m for m in methods if any(k[1] == m for k in groups)]
    datasets = sorted({ds for ds, m in groups if m in (column_methods or methods)})
    if not methods or not datasets:
        return []
    out = ["", f"### {title}", "", "| method | " + " | ".join(datasets) + " |", "|" + "---|" * (len(datasets) + 1)]
    for m in methods:
        out.append(f"| {m} | " + " | ".join(value(groups[(ds, m)]) if (ds, m) in groups else "–" for ds in datasets) + " |")
    return out


def cd_and_topology(rs):
    ok = [r for r in rs if "failed" not in r]
    if not ok:
        return "failed"
    v = [r["cd_l1"] for r in ok if r.get("cd_l1") is not None]
    if not v:  # no reference surface: the Dice of the resliced contours instead
        d = [r["dice"] for r in ok if r.get("dice") is not None]
        return f"Dice {statistics.mean(d):.3f}" if d else "–"
    sd = statistics.stdev(v) if len(v) > 1 else 0.0
    return f"{statistics.mean(v):.3f} ± {sd:.3f} · {right_topology(ok)}/{len(rs)}"


def volume_error(rs):
    if all("failed" in r for r in rs):
        return "failed"
    v = [r["volume_error_pct"] for r in rs if "failed" not in r and r.get("volume_error_pct") is not None]
    return f"{statistics.mean(v):+.1f}" if v else "–"


all_methods = sorted({m for _, m in groups})
main = [m for m in args.main.split(",") if m] or all_methods
ablation = [m for m in args.ablation.split(",") if m and m != "none"]
lines += pivot("Main methods: CD-L1 mm (mean ± sd over seeds) · seeds with the right components and genus", main,
               cd_and_topology)
lines += pivot("Main methods: volume error % (mean over seeds)", main, volume_error)


def pose_error(rs):
    """The image corners' RMS error against the true poses (simulated sweeps), before → after the refinement."""
    v = [(r["pose_error_before_mm"], r["pose_error_after_mm"]) for r in rs if r.get("pose_error_after_mm") is not None]
    if not v:
        return "–"
    b, a = statistics.mean(x for x, _ in v), statistics.mean(y for _, y in v)
    return f"{b:.3f} → {a:.3f}"


if any(r.get("pose_error_after_mm") is not None for r in rows):
    lines += pivot("Pose error mm (image corners, RMS against the true poses): before → after the refinement", main,
                   pose_error)
# The ablation's columns: where its own methods ran (a main method among its rows also ran elsewhere).
own = [m for m in ablation if m not in main] or ablation
lines += pivot("Ablation: CD-L1 mm (mean ± sd over seeds) · seeds with the right components and genus", ablation,
               cd_and_topology, own)
lines += pivot("Ablation: volume error % (mean over seeds)", ablation, volume_error, own)
text = "\n".join(lines) + "\n"
if failures:
    text += "\nFailed cells:\n" + "\n".join(failures) + "\n"
with open(out_md + ".partial", "w") as f:
    f.write(text)
os.replace(out_csv + ".partial", out_csv)
os.replace(out_md + ".partial", out_md)
