#!/usr/bin/env python3
"""The experiment workflow (workflow/Snakefile): the default matrix and the Slurm profile plan (dry runs); a tiny matrix
really runs, puts a failing method's reason in its table cell while the other cells finish, and a second run redoes
nothing. Exit 77 (skipped) without snakemake.  usage: test_workflow.py BUILD_DIR"""
import os, re, shutil, subprocess, sys, tempfile

build = os.path.abspath(sys.argv[1])
root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
snakefile = os.path.join(root, "workflow", "Snakefile")
if not shutil.which("snakemake"):
    print("snakemake is not installed: skipped")
    sys.exit(77)
work = tempfile.mkdtemp(prefix="pns_workflow_")
failures = []


def snakemake(*args):
    r = subprocess.run(["snakemake", "-s", snakefile, "-d", work, "--config", f"build={build}", f"out={work}/out",
                        *args], capture_output=True, text=True)
    return r.returncode, r.stdout + r.stderr


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAILED:", what)


# The default matrix: 3 phantoms × 3 noise levels × 3 methods × 4 seeds = 108 cells, 9 simulations, one table.
rc, text = snakemake("-n", "-j", "2", "--nolock")
check(rc == 0, "dry run of the default config: " + text[-500:])
check(re.search(r"\ncell\s+108\s", text) and re.search(r"\nsimulate\s+9\s", text) and re.search(r"\nside_by_side\s+1\s", text),
      "default plan: 108 cells, 9 simulations, one picture of meshes\n" + text[-800:])
rc, text = snakemake("-n", "--profile", os.path.join(root, "workflow", "profiles", "slurm"))
check(rc == 0, "dry run with the Slurm profile: " + text[-500:])

tiny = os.path.join(work, "tiny.yaml")
with open(tiny, "w") as f:
    f.write('phantoms: [sphere]\ntracking_noise_mm: [1.0]\nmethods: ["iso=-method iso", "broken=-preset nosuch"]\nlearner_seeds: [1]\n'
            'distance_samples: 5000\ndistance_repeats: 1\ncontour_overlap: true\n')
rc, text = snakemake("--configfile", tiny, "-j", "2", "--profile", os.path.join(root, "workflow", "profiles", "local"))
check(rc == 0, "tiny matrix runs: " + text[-1500:])
md_path = os.path.join(work, "out", "results.md")
md = open(md_path).read() if os.path.exists(md_path) else ""
print(md)
iso = [l for l in md.splitlines() if l.startswith("| sphere_s1_t1.0 | iso |")]
check(len(iso) == 1 and "failed" not in iso[0] and " 0." in iso[0], "the iso row has its numbers")
check("| sphere_s1_t1.0 | broken | failed |" in md, "the broken method's cell says failed")
check("broken / seed 1: reconstruct: pcl_us_reconstruct: error: option -preset" in md, "and why")
csv_path = os.path.join(work, "out", "results.csv")
rows = open(csv_path).read().splitlines() if os.path.exists(csv_path) else []
check(len(rows) == 3 and rows[0].startswith("dataset,method,seed,failed,cd_l1"), "results.csv: a header and 2 cells")
for picture in ("cd_vs_noise.png", "accuracy_vs_time.png", "meshes_sphere_s1_t1.0.png"):
    path = os.path.join(work, "out", picture)
    check(os.path.exists(path) and open(path, "rb").read(8) == b"\x89PNG\r\n\x1a\n", picture + " is a PNG")
rc, text = snakemake("--configfile", tiny, "-j", "2")
check(rc == 0 and "Nothing to be done" in text, "a second run redoes nothing: " + text[-500:])
shutil.rmtree(work, ignore_errors=True)
sys.exit(1 if failures else 0)
