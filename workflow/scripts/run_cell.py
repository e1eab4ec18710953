#!/usr/bin/env python3
"""One cell of the experiment matrix: pcl_us_reconstruct with a method's flags at a learner seed, then the mesh against
the truth (pcl_mesh_distance, pcl_mesh_topology for area and volume, optionally pcl_contour_overlap). Writes one JSON.
A failing step is recorded in that JSON ("failed": the step and the tool's last line) and the script still exits 0,
so the tables show the failure in its cell and the other cells go on."""
import argparse, json, os, shlex, sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cell_steps  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--build", required=True)
ap.add_argument("--sequence", required=True)
ap.add_argument("--config", default="")
ap.add_argument("--truth", default="", help="the reference surface; without it only the masks judge the mesh")
ap.add_argument("--flags", default="")
ap.add_argument("--seed", required=True)
ap.add_argument("--threads", default="1")
ap.add_argument("--samples", default="100000")
ap.add_argument("--repeats", default="3")
ap.add_argument("--overlap", action="store_true")
ap.add_argument("--label", default="")
ap.add_argument("--dataset_failed", default="", help="where a failed simulation left its error (the cell reports it)")
ap.add_argument("--out", required=True, help="the cell's JSON; its mesh, logs and tool JSONs go beside it")
a = ap.parse_args()
stem = a.out[: -len(".json")] if a.out.endswith(".json") else a.out
B = os.path.abspath(a.build)
cell = {"label": a.label, "seed": int(a.seed), "flags": a.flags, "sequence": a.sequence}


def step(name, cmd):
    return cell_steps.step(cell, stem, name, cmd)


def finish():
    cell_steps.finish(cell, a.out)


if a.dataset_failed and os.path.exists(a.dataset_failed):
    cell["failed"] = "simulate: " + (open(a.dataset_failed, errors="replace").read().strip() or "failed")
    finish()
mesh = stem + ".ply"
cmd = [os.path.join(B, "pcl_us_reconstruct"), a.sequence, mesh, "-seed", a.seed, "-json", stem + "_reconstruct.json",
       "-progress", "1000000", "-threads", a.threads] + (["-config", a.config] if a.config else []) + shlex.split(a.flags)
ok, wall, peak = step("reconstruct", cmd)
if not ok:
    finish()
rec = json.load(open(stem + "_reconstruct.json"))
timings = rec.get("timings", {})
cell.update(wall_s=wall, peak_mib=peak, reconstruction_s=timings.get("reconstruction_s", timings.get("meshing_s")),  # iso: its meshing
            training_s=timings.get("training_s"), components=rec["counts"]["components"], genus=rec["counts"]["genus"],
            watertight=rec["counts"]["watertight"])
pr = rec.get("pose_refinement")
if pr:  # the image corners' error against the simulator's true poses, before and after the refinement
    cell.update(poses_refined=pr["refined"], refine_s=rec.get("timings", {}).get("refining_poses_s"))
    if "pose_error_after" in pr:
        cell.update(pose_error_before_mm=pr["pose_error_before"]["rms_corner_mm"],
                    pose_error_after_mm=pr["pose_error_after"]["rms_corner_mm"])

if a.truth:
    ok, _, _ = step("distance", [os.path.join(B, "pcl_mesh_distance"), mesh, a.truth, "-samples", a.samples,
                                 "-repeats", a.repeats, "-json", stem + "_distance.json"])
    if not ok:
        finish()
    d = json.load(open(stem + "_distance.json"))
    for key, name in (("CD-L1", "cd_l1"), ("CD-L2 (mm^2)", "cd_l2"), ("HD", "hd"), ("HD95", "hd95"), ("AAD", "aad")):
        cell[name] = d["mean"][key]
        cell[name + "_sd"] = d["std"][key]

ok, _, _ = step("topology", [os.path.join(B, "pcl_mesh_topology"), mesh] + ([a.truth] if a.truth else []) +
                ["-json", stem + "_topology.json"])
if not ok:
    finish()
t = json.load(open(stem + "_topology.json"))
mt = t[mesh]
cell.update(area=mt["area"], volume=mt["volume"])
if a.truth:
    tt = t[a.truth]
    cell.update(truth_area=tt["area"], truth_volume=tt["volume"], truth_components=tt["components"],
                truth_genus=tt["genus"])
    cell["area_error_pct"] = 100 * (mt["area"] / tt["area"] - 1) if tt["area"] else float("nan")
    cell["volume_error_pct"] = 100 * (mt["volume"] / tt["volume"] - 1) if tt["volume"] else float("nan")

if a.overlap:
    cmd = [os.path.join(B, "pcl_contour_overlap"), mesh, a.sequence, "-json", stem + "_overlap.json"]
    ok, _, _ = step("overlap", cmd + (["-config", a.config] if a.config else []))
    if not ok:
        finish()
    o = json.load(open(stem + "_overlap.json"))
    cell.update(dice=o["mean_dice"], iou=o["mean_iou"])
finish()
