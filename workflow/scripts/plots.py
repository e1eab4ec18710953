#!/usr/bin/env python3
"""Pictures of results.csv: CD-L1 against tracking noise per phantom and method (mean, error bar = sd over
seeds), and accuracy against reconstruction time (every cell). Failed cells are left out (they are in results.md).
  plots.py results.csv cd_vs_noise.png accuracy_vs_time.png [main,methods]
The noise picture shows the main methods only (default: every method); the time picture every method."""
import csv, re, statistics, sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = [r for r in csv.DictReader(open(sys.argv[1])) if not r["failed"] and r["cd_l1"]]
for r in rows:
    m = re.match(r"(.+)_s(\d+)_t([0-9.]+)$", r["dataset"])
    r["phantom"], r["noise"] = (m.group(1), float(m.group(3))) if m else (r["dataset"], float("nan"))
phantoms = sorted({r["phantom"] for r in rows})
all_methods = sorted({r["method"] for r in rows})
colour = {m: plt.cm.tab20(i % 20) for i, m in enumerate(all_methods)}
methods = [m for m in (sys.argv[4].split(",") if len(sys.argv) > 4 else all_methods) if m in all_methods]

fig, axes = plt.subplots(1, max(1, len(phantoms)), figsize=(4 * max(1, len(phantoms)), 3.4), squeeze=False)
for ax, ph in zip(axes[0], phantoms):
    for k, m in enumerate(methods):
        by_noise = {}
        for r in rows:
            if r["phantom"] == ph and r["method"] == m:
                by_noise.setdefault(r["noise"], []).append(float(r["cd_l1"]))
        xs = sorted(by_noise)
        if not xs:
            continue
        mean = [statistics.mean(by_noise[x]) for x in xs]
        sd = [statistics.stdev(by_noise[x]) if len(by_noise[x]) > 1 else 0 for x in xs]
        off = (k - (len(methods) - 1) / 2) * 0.02 * (max(xs) - min(xs) or 1)  # side by side at one noise level
        ax.errorbar([x + off for x in xs], mean, yerr=sd, marker="o", capsize=3, label=m, color=colour[m])
    ax.set_title(ph)
    ax.set_xlabel("tracking noise, mm (std per axis)")
    ax.set_ylabel("CD-L1 to the truth, mm")
    ax.grid(alpha=0.3)
axes[0][0].legend(fontsize=8)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=120)

fig, ax = plt.subplots(figsize=(5.5, 4))
for m in all_methods:
    pts = [(float(r["reconstruction_s"]), float(r["cd_l1"])) for r in rows if r["method"] == m and r["reconstruction_s"]]
    if pts:
        ax.scatter(*zip(*pts), label=m, color=colour[m], s=18)
ax.set_xscale("log")
ax.set_xlabel("reconstruction time, s (2-core machine, as run)")
ax.set_ylabel("CD-L1 to the truth, mm")
ax.set_title("accuracy against time, every cell")
ax.grid(alpha=0.3, which="both")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(sys.argv[3], dpi=120)
