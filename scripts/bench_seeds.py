#!/usr/bin/env python3
"""Accuracy over learner seeds, side by side (a benchmark, never a test): simulated sweeps of the built-in phantoms
(the simulator's default corruption and tracking noise, sweep seed 1, as scripts/bench_end_to_end.sh) → each
configuration of pcl_us_reconstruct at each learner seed → CD-L1, HD95, components, genus against the truth, the
reconstruction's own phase times (sampling + training + meshing) and peak memory. Prints per-run rows and a summary
per phantom × configuration (mean ± sd and the worst seed) as Markdown.

  python3 scripts/bench_seeds.py [--phantoms vertebra,torus,carotid] [--seeds 2024,1,2,3] [--out out/seeds]
        [--threads N] [--sweep-seed S] CONFIG ...

A CONFIG is "label=flags", e.g. "fast=-preset fast" or "grid=-preset grid -grid_smooth 0.1". Runs that exist (their
JSON is in --out) are reused, so an interrupted run resumes; delete the folder to start again.
"""
import argparse, json, os, re, statistics, subprocess, sys, time

ap = argparse.ArgumentParser()
ap.add_argument("configs", nargs="+")
ap.add_argument("--phantoms", default="vertebra,torus,carotid")
ap.add_argument("--seeds", default="2024,1,2,3")
ap.add_argument("--out", default="out/seeds")
ap.add_argument("--build", default="build")
ap.add_argument("--threads", type=int, default=0, help="learner threads (0 = all cores)")
ap.add_argument("--sweep-seed", default="1", help="the simulator's seed (corruption and tracking noise): held-out data")
args = ap.parse_args()
B = os.path.abspath(args.build)


def run(cmd, log):
    with open(log, "w") as f:
        t0 = time.time()
        r = subprocess.run(["/usr/bin/time", "-f", "PEAK_KIB %M"] + cmd, stdout=f, stderr=subprocess.STDOUT)
        wall = time.time() - t0
    text = open(log).read()
    m = re.findall(r"PEAK_KIB (\d+)", text)
    return r.returncode, wall, int(m[-1]) / 1024 if m else float("nan")


rows = []
for ph in args.phantoms.split(","):
    d = os.path.join(args.out, ph)
    os.makedirs(d, exist_ok=True)
    seq, cfg, truth = (os.path.join(d, ph + s) for s in (".igs.mha", "_config.xml", "_truth.ply"))
    if not os.path.exists(truth):
        subprocess.run([os.path.join(B, "pcl_us_simulate"), d, "-phantom", ph, "-seed", args.sweep_seed,
                        "-json", os.path.join(d, "sim.json")], check=True, stdout=subprocess.DEVNULL)
    truth_genus = json.load(open(os.path.join(d, "sim.json"))).get("expected_genus")
    for c in args.configs:
        label, _, flags = c.partition("=")
        for seed in args.seeds.split(","):
            stem = os.path.join(d, f"{label}_{seed}")
            rj, dj = stem + ".json", stem + "_distance.json"
            if not (os.path.exists(rj) and os.path.exists(dj)):
                cmd = [os.path.join(B, "pcl_us_reconstruct"), seq, "-config", cfg, stem + ".ply", "-seed", seed,
                       "-json", rj, "-progress", "100000"] + flags.split()
                if args.threads:
                    cmd += ["-threads", str(args.threads)]
                rc, wall, peak = run(cmd, stem + ".log")
                if rc != 0:
                    rows.append(dict(phantom=ph, label=label, seed=seed, failed=True))
                    print(f"{ph} {label} {seed}: failed, see {stem}.log", file=sys.stderr)
                    continue
                rec = json.load(open(rj))
                rec["_wall_s"], rec["_peak_mib"] = wall, peak
                json.dump(rec, open(rj, "w"), indent=1)
                subprocess.run([os.path.join(B, "pcl_mesh_distance"), stem + ".ply", truth, "-samples", "100000",
                                "-repeats", "3", "-json", dj], check=True, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
            rec, dist = json.load(open(rj)), json.load(open(dj))
            recon = rec["timings"]["reconstruction_s"]  # sampling + training + meshing
            row = dict(phantom=ph, label=label, seed=seed, truth_genus=truth_genus,
                       cd=dist["mean"]["CD-L1"], hd95=dist["mean"]["HD95"],
                       comps=rec["counts"]["components"], genus=rec["counts"]["genus"], recon_s=recon,
                       wall_s=rec["_wall_s"], peak=rec["_peak_mib"])
            rows.append(row)
            print(f"{ph} {label} {seed}: CD-L1 {row['cd']:.4f} HD95 {row['hd95']:.3f} "
                  f"{row['comps']}/{row['genus']} recon {recon:.1f} s", file=sys.stderr)

print("| phantom | config | seed | CD-L1 mm | HD95 mm | components / genus (truth) | reconstruction s | wall s | peak MiB |")
print("|---|---|---|---|---|---|---|---|---|")
for r in rows:
    if r.get("failed"):
        print(f"| {r['phantom']} | {r['label']} | {r['seed']} | failed | | | | | |")
        continue
    print(f"| {r['phantom']} | {r['label']} | {r['seed']} | {r['cd']:.4f} | {r['hd95']:.3f} | {r['comps']} / {r['genus']} "
          f"(1 / {r['truth_genus']}) | {r['recon_s']:.1f} | {r['wall_s']:.1f} | {r['peak']:.0f} |")
print()
print("| phantom | config | CD-L1 mean ± sd (worst) | HD95 mean ± sd (worst) | right topology | reconstruction s mean (max) | peak MiB max |")
print("|---|---|---|---|---|---|---|")
groups = {}
for r in rows:
    if not r.get("failed"):
        groups.setdefault((r["phantom"], r["label"]), []).append(r)
for (ph, label), rs in groups.items():
    def ms(key):
        v = [r[key] for r in rs]
        sd = statistics.stdev(v) if len(v) > 1 else 0.0
        return f"{statistics.mean(v):.3f} ± {sd:.3f} ({max(v):.3f})"
    right = sum(1 for r in rs if r["comps"] == 1 and r["genus"] == r["truth_genus"])
    t = [r["recon_s"] for r in rs]
    print(f"| {ph} | {label} | {ms('cd')} | {ms('hd95')} | {right} of {len(rs)} | {statistics.mean(t):.1f} ({max(t):.1f}) "
          f"| {max(r['peak'] for r in rs):.0f} |")
