#!/usr/bin/env python3
"""The experiment workflow (workflow/Snakefile): the default matrix and the Slurm profile plan (dry runs); a tiny matrix
(two datasets, two methods and an ablation method, one seed) really runs, its tables hold the cells' values, a failing
method's reason is in its table cell while the other cells finish, a second run redoes nothing, and a deleted cell is
the only one computed again. Exit 77 (skipped) without snakemake.  usage: test_workflow.py BUILD_DIR"""
import json, os, re, shutil, subprocess, sys, tempfile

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


# The default matrix: 3 phantoms × 3 noise levels × 3 methods × 4 seeds = 108 cells, and the ablation at 1 mm: 3
# phantoms × 5 methods not in the main list × 4 seeds = 60; 9 simulations, one table.
rc, text = snakemake("-n", "-j", "2", "--nolock")
check(rc == 0, "dry run of the default config: " + text[-500:])
check(re.search(r"\ncell\s+168\s", text) and re.search(r"\nsimulate\s+9\s", text) and re.search(r"\nside_by_side\s+1\s", text),
      "default plan: 168 cells, 9 simulations, one picture of meshes\n" + text[-800:])
rc, text = snakemake("-n", "--profile", os.path.join(root, "workflow", "profiles", "slurm"))
check(rc == 0, "dry run with the Slurm profile: " + text[-500:])
# The 15000-step reference's matrix (for a cluster): 3 phantoms × 3 methods × 4 seeds.
rc, text = snakemake("-n", "--configfile", os.path.join(root, "workflow", "reference.yaml"), "--profile",
                     os.path.join(root, "workflow", "profiles", "slurm"))
check(rc == 0 and re.search(r"\ncell\s+36\s", text), "dry run of workflow/reference.yaml on Slurm: " + text[-800:])
# The phantom matrices, whatever is already computed here (-F): the new phantoms (3 × 3 methods × 4 seeds) and the
# outward-bias knobs (3 phantoms × 6 settings × 2 seeds), the warm start (6 phantoms × 2 methods × 4 seeds), SCC's
# weight in spacings (6 phantoms × 5 methods × 2 seeds), the warm start with it (6 phantoms × 2 methods × 4 seeds).
for name, cells, sims in (("phantoms.yaml", 36, 3), ("bias.yaml", 36, 3), ("warm_start.yaml", 48, 6),
                          ("scc_spacing.yaml", 60, 6), ("warm_scc.yaml", 48, 6)):
    rc, text = snakemake("-n", "-F", "-j", "2", "--nolock", "--configfile", os.path.join(root, "workflow", name))
    check(rc == 0 and re.search(r"\ncell\s+%d\s" % cells, text) and re.search(r"\nsimulate\s+%d\s" % sims, text),
          "dry run of workflow/%s: %d cells, %d simulations\n" % (name, cells, sims) + text[-800:])

tiny = os.path.join(work, "tiny.yaml")
# A "real" dataset with masks but no reference surface: a sweep simulated beforehand, as a recorded one would be there.
r = subprocess.run([os.path.join(build, "pcl_us_simulate"), os.path.join(work, "real"), "-name", "sweep", "-phantom",
                    "sphere", "-seed", "3"], capture_output=True, text=True)
check(r.returncode == 0, "the real dataset's sweep: " + r.stderr[-300:])
with open(tiny, "w") as f:
    f.write('phantoms: [sphere, nosuch]\ntracking_noise_mm: [0.5, 1.0]\nmethods: ["iso=-method iso", "broken=-preset nosuch"]\n'
            'ablation_noise_mm: [1.0]\nablation_methods: ["iso=-method iso", "iso_raw=-method iso -sigma 0"]\n'
            'learner_seeds: [1]\ndistance_samples: 5000\ndistance_repeats: 1\ncontour_overlap: true\n'
            f'real: {{masks_only: {{sequence: {work}/real/sweep.igs.mha, config: {work}/real/sweep_config.xml}}, '
            # two broken dataset entries: an unknown phantom (above) and a sequence that is not there
            f'missing: {{sequence: {work}/nowhere.igs.mha, truth: {work}/nowhere.ply}}}}\n')
rc, text = snakemake("--configfile", tiny, "-j", "2", "--profile", os.path.join(root, "workflow", "profiles", "local"))
check(rc == 0, "tiny matrix runs: " + text[-1500:])
md_path = os.path.join(work, "out", "results.md")
md = open(md_path).read() if os.path.exists(md_path) else ""
print(md)
for ds in ("sphere_s1_t0.5", "sphere_s1_t1.0"):
    iso = [l for l in md.splitlines() if l.startswith(f"| {ds} | iso |")]
    cell_path = os.path.join(work, "out", ds, "iso", "seed1.json")
    cell = json.load(open(cell_path)) if os.path.exists(cell_path) else {}
    check(len(iso) == 1 and "failed" not in iso[0] and f"| {cell.get('cd_l1', -1):.3f} ± 0.000" in iso[0],
          f"the {ds} iso row has its cell's CD-L1 ({cell.get('cd_l1')})")
    check(f"| {ds} | broken | failed |" in md, f"the broken method's {ds} cell says failed")
check("broken / seed 1: reconstruct: pcl_us_reconstruct: error: option -preset" in md, "and why")
check("| sphere_s1_t1.0 | iso_raw |" in md and "| sphere_s1_t0.5 | iso_raw |" not in md,
      "the ablation method ran at the ablation noise only")
ablation = md.split("### Ablation: CD-L1")[1].split("###")[0] if "### Ablation: CD-L1" in md else ""
check("| method | masks_only | missing | nosuch_s1_t1.0 | sphere_s1_t1.0 |" in ablation and "| iso |" in ablation and "| iso_raw |" in ablation,
      "the ablation table (methods as rows, the ablation datasets as columns):\n" + ablation)
csv_path = os.path.join(work, "out", "results.csv")
rows = open(csv_path).read().splitlines() if os.path.exists(csv_path) else []
# 6 datasets × 2 main methods + the ablation method on the 4 at 1 mm or real
check(len(rows) == 17 and rows[0].startswith("dataset,method,seed,failed,cd_l1"), "results.csv: a header and 16 cells")
check("| nosuch_s1_t1.0 | iso | failed |" in md and "nosuch_s1_t1.0 / iso / seed 1: simulate: " in md and
      "nosuch" in md.split("nosuch_s1_t1.0 / iso / seed 1: simulate: ")[1].splitlines()[0],
      "an unknown phantom fails its cells only, naming it")
check("| missing | iso | failed |" in md and "nowhere.igs.mha" in md.split("missing / iso / seed 1: ")[1].splitlines()[0],
      "a missing sequence fails its cells only, naming the file")
masks_only = [l for l in md.splitlines() if l.startswith("| masks_only | iso |")]
check(len(masks_only) == 1 and "| – of 1 |" in masks_only[0] and re.search(r"\| 0\.\d{3} ± 0\.000 \(0\.\d{3}\) \| [0-9.]+ ± ", masks_only[0]),
      "a dataset without a reference surface: no distance, no right topology, its Dice: " + str(masks_only))
for picture in ("cd_vs_noise.png", "accuracy_vs_time.png", "meshes_sphere_s1_t0.5.png"):
    path = os.path.join(work, "out", picture)
    check(os.path.exists(path) and open(path, "rb").read(8) == b"\x89PNG\r\n\x1a\n", picture + " is a PNG")
rc, text = snakemake("--configfile", tiny, "-j", "2")
check(rc == 0 and "Nothing to be done" in text, "a second run redoes nothing: " + text[-500:])
# One cell's result deleted (with the tables, as docs/experiments.md says): only that cell is computed again.
os.remove(os.path.join(work, "out", "sphere_s1_t1.0", "iso_raw", "seed1.json"))
for table in ("results.csv", "results.md"):
    os.remove(os.path.join(work, "out", table))
rc, text = snakemake("--configfile", tiny, "-j", "2")
check(rc == 0 and re.search(r"\ncell\s+1\s", text) and not re.search(r"\nsimulate\s", text),
      "after deleting one cell only it is recomputed: " + text[-800:])
check(os.path.exists(os.path.join(work, "out", "sphere_s1_t1.0", "iso_raw", "seed1.json")), "and it is back")

# The surface-scan matrix (workflow/surface_scans.smk): its default plan, and a tiny one run for real.
surface = os.path.join(root, "workflow", "surface_scans.smk")


def surface_snakemake(*args, config=()):
    r = subprocess.run(["snakemake", "-s", surface, "-d", work, *args, "--config", f"build={build}", f"out={work}/surface",
                        *config], capture_output=True, text=True)
    return r.returncode, r.stdout + r.stderr


# 6 shapes × 3 noise levels × 4 seeds × (3 densities + a one-sided scan) = 288 clouds × 4 methods, and small_network on
# the first seed's 30 000-point and one-sided clouds (36): 1188 cells, 6 truths, 288 samplings.
rc, text = surface_snakemake("-n", "-j", "2", "--nolock")
check(rc == 0 and re.search(r"\ncell\s+1188\s", text) and re.search(r"\ntruth\s+6\s", text) and
      re.search(r"\nsample\s+288\s", text), "dry run of the surface-scan matrix: 1188 cells\n" + text[-800:])
rc, text = surface_snakemake("-n", "--profile", os.path.join(root, "workflow", "profiles", "slurm"))
check(rc == 0, "the surface-scan matrix on the Slurm profile: " + text[-500:])
rc, text = surface_snakemake("-j", "2", config=("shapes=[sphere]", "points=[3000]", "noise_mm=[0.1]", "sample_seeds=[1]",
                                                "view_points=3000", "single_seed_methods=[]", "distance_samples=5000",
                                                'methods=["default=neural","poisson_true=poisson_true","broken=neural -preset nosuch"]'))
check(rc == 0, "the tiny surface-scan matrix runs: " + text[-1500:])
md_path = os.path.join(work, "surface", "surface_results.md")
md = open(md_path).read() if os.path.exists(md_path) else ""
print(md)
closed = [l for l in md.splitlines() if l.startswith("| sphere | 0.1 |")]
cell_path = os.path.join(work, "surface", "sphere_p3000_n0.1_s1", "default.json")
cell = json.load(open(cell_path)) if os.path.exists(cell_path) else {}
check(len(closed) == 2 and f"| {cell.get('aad', -1):.3f} ± 0.000" in closed[0] and " / 1/1 (pieces 1) / " in closed[0]
      and "failed: reconstruct: pcl_neural_surface: error: option -preset" in closed[0],
      "the closed sphere's row: the default's CD-L1, the broken method's reason: " + str(closed))
view = os.path.join(work, "surface", "sphere_view_n0.1_s1", "default.json")
vc = json.load(open(view)) if os.path.exists(view) else {}
check(vc.get("watertight") is False and 0 < vc.get("aad_seen", -1) < 0.3 and vc.get("normals") == "estimated",
      "the one-sided sphere: open, scored on the part seen, from estimated normals: " + str(vc))
shutil.rmtree(work, ignore_errors=True)
sys.exit(1 if failures else 0)
