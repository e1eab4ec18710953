#!/usr/bin/env python3
"""The cells' JSONs → results.csv (one row per cell) and results.md (per dataset × method: mean ± sd over the learner
seeds, the worst seed in brackets; topology as "right in k of n"; a failed cell is counted and its reason listed)."""
import csv, json, math, os, statistics, sys

out_csv, out_md, cells = sys.argv[1], sys.argv[2], sys.argv[3:]
rows = []
for path in cells:
    r = json.load(open(path))
    parts = path.replace("\\", "/").split("/")
    r["dataset"], r["method"] = parts[-3], parts[-2]
    rows.append(r)

keys = ["dataset", "method", "seed", "failed", "cd_l1", "cd_l1_sd", "cd_l2", "hd", "hd95", "aad", "components", "genus",
        "truth_genus", "watertight", "area_error_pct", "volume_error_pct", "dice", "iou", "reconstruction_s", "training_s",
        "wall_s", "peak_mib", "flags"]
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
    right = sum(1 for r in ok if r["components"] == r.get("truth_components", 1) and r["genus"] == r.get("truth_genus"))
    g = lambda k: [r.get(k) for r in ok]
    lines.append(f"| {ds} | {m} | {stat(g('cd_l1'))}{note} | {stat(g('hd'))} | {stat(g('hd95'))} | {stat(g('aad'))} | "
                 f"{right} of {len(ok)} | {stat(g('components'), digits=1)} | {stat(g('genus'), digits=1)} "
                 f"({ok[0].get('truth_genus')}) | {stat(g('volume_error_pct'), worst=lambda v: max(v, key=abs), digits=1)} | "
                 f"{stat(g('area_error_pct'), worst=lambda v: max(v, key=abs), digits=1)} | "
                 f"{stat(g('dice'), worst=min)} | {stat(g('reconstruction_s'), digits=1)} | {stat(g('peak_mib'), digits=0)} |")
text = "\n".join(lines) + "\n"
if failures:
    text += "\nFailed cells:\n" + "\n".join(failures) + "\n"
with open(out_md + ".partial", "w") as f:
    f.write(text)
os.replace(out_csv + ".partial", out_csv)
os.replace(out_md + ".partial", out_md)
