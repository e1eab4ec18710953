#!/usr/bin/env python3
"""One cell of the surface-scan matrix: a method on a sampled cloud (x y z nx ny nz: the true normals), then the mesh
against the truth (pcl_mesh_distance: CD-L1, HD95, accuracy, completeness; on a one-sided scan also completeness
against the part seen) and its topology (pcl_mesh_topology). Methods:
  neural FLAGS            pcl_neural_surface on the points alone (x y z), with FLAGS (a preset, ...)
  neural_normals FLAGS    the same given the true normals
  poisson_true            pcl::Poisson depth 8 given the true normals (build/benchmarks/poisson_reference)
  poisson_estimated       pcl::Poisson with normals from pcl::NormalEstimation (20 neighbours, away from the centroid)
Writes one JSON; a failing step is recorded in it ("failed") and the script exits 0, so the table shows the failure."""
import argparse, json, os, shlex, sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cell_steps  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--build", required=True)
ap.add_argument("--cloud", required=True)
ap.add_argument("--truth", required=True)
ap.add_argument("--seen", default="", help="the truth of the part seen (a one-sided scan)")
ap.add_argument("--method", required=True, help="neural | neural_normals | poisson_true | poisson_estimated, then flags")
ap.add_argument("--seed", default="1")
ap.add_argument("--threads", default="1")
ap.add_argument("--samples", default="100000")
ap.add_argument("--label", default="")
ap.add_argument("--out", required=True)
a = ap.parse_args()
stem = a.out[: -len(".json")]
B = os.path.abspath(a.build)
kind, *flags = shlex.split(a.method)
cell = {"label": a.label, "method": a.method, "cloud": a.cloud, "seed": int(a.seed)}


def step(name, cmd):
    return cell_steps.step(cell, stem, name, cmd)


def finish():
    cell_steps.finish(cell, a.out)


mesh = stem + ".ply"  # kept, so that a cell can be scored again
points = stem + "_points.xyz"
if kind in ("neural", "poisson_estimated"):  # the points alone
    with open(a.cloud) as src, open(points, "w") as dst:
        dst.writelines(" ".join(l.split()[:3]) + "\n" for l in src if l.strip())
if kind in ("neural", "neural_normals"):
    cmd = [os.path.join(B, "pcl_neural_surface"), points if kind == "neural" else a.cloud, mesh, "-seed", a.seed,
           "-threads", a.threads, "-json", stem + "_reconstruct.json", "-progress", "1000000"] + flags
elif kind in ("poisson_true", "poisson_estimated"):
    cmd = [os.path.join(B, "benchmarks", "poisson_reference"), a.cloud if kind == "poisson_true" else points, mesh] + flags
else:
    cell["failed"] = f"unknown method kind '{kind}'"
    finish()
run = stem + "_run.json"  # the reconstruction's wall time and memory, kept so that a cell can be scored again
if os.path.exists(run) and os.path.exists(mesh):
    cell.update(json.load(open(run)))
else:
    ok, wall, peak = step("reconstruct", cmd)
    if os.path.exists(points):
        os.remove(points)
    if not ok:
        finish()
    cell.update(wall_s=wall, peak_mib=peak)
    with open(run, "w") as f:
        json.dump({"wall_s": wall, "peak_mib": peak}, f)
if os.path.exists(points):
    os.remove(points)
if kind.startswith("neural"):
    counts = json.load(open(stem + "_reconstruct.json")).get("counts", {})
    cell.update(cloud_kind=counts.get("cloud_kind", ""), normals=counts.get("normals", ""),
                faces_trimmed=counts.get("faces_trimmed", 0))

ok, _, _ = step("distance", [os.path.join(B, "pcl_mesh_distance"), mesh, a.truth, "-samples", a.samples,
                             "-repeats", "1", "-json", stem + "_distance.json"])
if not ok:
    finish()
d = json.load(open(stem + "_distance.json"))["all_samples"]
# CD-L1 from samples to samples (as the sweeps' tables) and exact (point to triangle: AAD; free of the samples' spacing)
cell.update(cd_l1=d["CD-L1"], hd95=d["HD95"], accuracy=d["accuracy"], completeness=d["completeness"], aad=d["AAD"],
            accuracy_exact=d["accuracy AAD"], completeness_exact=d["completeness AAD"])
if a.seen:  # a one-sided scan: completeness against what was seen; its CD-L1 = mean of accuracy and that
    ok, _, _ = step("seen", [os.path.join(B, "pcl_mesh_distance"), mesh, a.seen, "-samples", a.samples,
                             "-repeats", "1", "-json", stem + "_seen.json"])
    if not ok:
        finish()
    s = json.load(open(stem + "_seen.json"))["all_samples"]
    cell.update(completeness_seen=s["completeness AAD"],
                aad_seen=0.5 * (d["accuracy AAD"] + s["completeness AAD"]), hd95_seen=s["HD95"])

ok, _, _ = step("topology", [os.path.join(B, "pcl_mesh_topology"), mesh, a.truth, "-json", stem + "_topology.json"])
if not ok:
    finish()
t = json.load(open(stem + "_topology.json"))
m, tt = t[mesh], t[a.truth]
cell.update(components=m["components"], genus=m["genus"], watertight=m["watertight"],
            truth_components=tt["components"], truth_genus=tt["genus"])
finish()
