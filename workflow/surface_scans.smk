# The surface-scan comparison as a Snakemake workflow: truth meshes → sampled clouds (closed, and one-sided) → each
# method's mesh scored against the truth (scripts/surface_cell.py) → surface_results.csv / .md (surface_aggregate.py).
#   snakemake -s workflow/surface_scans.smk -j 2 --profile workflow/profiles/local
#   snakemake -s workflow/surface_scans.smk -n                                   # what would run
import os
import sys

configfile: os.path.join(workflow.basedir, "surface_scans.yaml")

B = config["build"]
OUT = config["out"]
SCRIPTS = os.path.join(workflow.basedir, "scripts")
ROOT = os.path.dirname(workflow.basedir)


def shape_entry(entry):
    name, _, source = str(entry).partition("=")
    return name, (source or name)


SHAPES = dict(shape_entry(s) for s in config["shapes"])
METHODS = dict(str(m).partition("=")[::2] for m in config["methods"])
SINGLE = set(config.get("single_seed_methods") or [])
SEEDS = [str(s) for s in config["sample_seeds"]]
POINTS = [str(p) for p in config["points"]]
NOISE = [str(n) for n in config["noise_mm"]]
MIDDLE = POINTS[len(POINTS) // 2]

CLOUDS = {}  # name → (shape, points or "view", noise, seed)
for s in SHAPES:
    for n in NOISE:
        for seed in SEEDS:
            for p in POINTS:
                CLOUDS[f"{s}_p{p}_n{n}_s{seed}"] = (s, p, n, seed)
            CLOUDS[f"{s}_view_n{n}_s{seed}"] = (s, "view", n, seed)


def wanted(cloud, method):
    s, p, n, seed = CLOUDS[cloud]
    return method not in SINGLE or (seed == SEEDS[0] and p in (MIDDLE, "view"))


CELLS = [f"{OUT}/{c}/{m}.json" for c in CLOUDS for m in METHODS if wanted(c, m)]

wildcard_constraints:
    shape="[A-Za-z0-9_.-]+?",
    cloud="[A-Za-z0-9_.-]+",
    method="[A-Za-z0-9_.-]+"


rule all:
    input:
        f"{OUT}/surface_results.csv",
        f"{OUT}/surface_results.md"


rule truth:
    output:
        f"{OUT}/truth/{{shape}}/truth.ply"
    log:
        f"{OUT}/truth/{{shape}}/simulate.log"
    params:
        source=lambda w: SHAPES[w.shape]
    shell:  # the simulator writes the phantom's truth mesh beside a sweep (the sweep is not used here)
        "{B}/pcl_us_simulate {OUT}/truth/{wildcards.shape} -name truth -phantom {params.source} -seed 1 > {log} 2>&1 && "
        "mv {OUT}/truth/{wildcards.shape}/truth_truth.ply {output} && rm -f {OUT}/truth/{wildcards.shape}/truth.igs.*"


def sample_args(w, output):
    """sample_surface.py's arguments for a cloud: N points (of view_points, those facing +z), noise, seed, normals."""
    shape, points, noise, seed = CLOUDS[w.cloud]
    if points == "view":
        return (f"{config['view_points']} {noise} {output.cloud} {seed} n "
                f"--view {config['view_normal_z']} --view_mesh {output.seen}")
    return f"{points} {noise} {output.cloud} {seed} n"


rule sample:
    input:
        lambda w: f"{OUT}/truth/{CLOUDS[w.cloud][0]}/truth.ply"
    output:
        cloud=f"{OUT}/{{cloud}}/cloud.xyz",
        seen=f"{OUT}/{{cloud}}/seen.ply"
    params:
        args=sample_args
    shell:  # a closed scan's seen part is all of it: an empty marker stands for it
        "python3 {ROOT}/scripts/sample_surface.py {input} {params.args} && touch {output.seen}"


rule cell:
    input:
        cloud=f"{OUT}/{{cloud}}/cloud.xyz",
        seen=f"{OUT}/{{cloud}}/seen.ply",
        truth=lambda w: f"{OUT}/truth/{CLOUDS[w.cloud][0]}/truth.ply"
    output:
        f"{OUT}/{{cloud}}/{{method}}.json"
    threads: int(config.get("threads_per_cell", 1))
    resources:
        cpus_per_task=lambda w, threads: threads
    params:
        method=lambda w: METHODS[w.method],
        seen=lambda w: f"--seen {OUT}/{w.cloud}/seen.ply" if CLOUDS[w.cloud][1] == "view" else ""
    shell:
        "python3 {SCRIPTS}/surface_cell.py --build {B} --cloud {input.cloud} --truth {input.truth} {params.seen} "
        "--method '{params.method}' --threads {threads} --label {wildcards.method} "
        "--samples {config[distance_samples]} --out {output}"


rule aggregate:
    input:
        CELLS
    output:
        csv=f"{OUT}/surface_results.csv",
        md=f"{OUT}/surface_results.md"
    params:
        methods=",".join(METHODS)
    shell:
        "python3 {SCRIPTS}/surface_aggregate.py {output.csv} {output.md} --methods {params.methods} -- {input}"
