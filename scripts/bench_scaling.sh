#!/usr/bin/env bash
# Cost against size (never part of the tests): one built-in phantom scaled ×1, ×2, ×3 (pcl_us_simulate -scale), its
# sweep at the simulator's defaults, reconstructed by the default (grid) and the ISO-surface: every phase's time (the
# tool's JSON timings), wall time and peak memory (/usr/bin/time), AAD (exact mean distance) / topology against the truth, the truth's
# surface area. Then a log-log plot of wall time and peak memory against the area, with the slopes.
#
#   BUILD=build OUT=out/scaling bash scripts/bench_scaling.sh            # sacrum ×1 ×2 ×3 (about 15 min on 2 cores)
#   PHANTOM=vertebra SCALES="1 2 4" bash scripts/bench_scaling.sh
#
# Environment: PHANTOM (sacrum), SCALES ("1 2 3"), METHODS ("grid iso"), SEED (1), OUT (out/scaling), BUILD (build).
# Writes $OUT/scaling.tsv (one row per scale and method; a method that fails, e.g. above the grid's 2^27 nodes, is
# a row with its error) and $OUT/scaling.png.
set -euo pipefail
cd "$(dirname "$0")/.."
B=${BUILD:-build}
PHANTOM=${PHANTOM:-sacrum}
SCALES=${SCALES:-"1 2 3"}
METHODS=${METHODS:-"grid iso"}
SEED=${SEED:-1}
OUT=${OUT:-out/scaling}
PY=/usr/bin/python3  # Debian's python3-matplotlib
[ -x "$B/pcl_us_reconstruct" ] || bash scripts/build.sh
mkdir -p "$OUT"
tsv="$OUT/scaling.tsv"
printf 'scale\tmethod\tarea_mm2\tframes\tmask_pixels\tvoxels\tsimulate_s\tloading_s\teq1_s\tvoxelising_s\tsampling_s\ttraining_s\tmeshing_s\twall_s\tpeak_mib\taad_mm\tpieces\tgenus\ttruth_genus\terror\n' > "$tsv"
# json FILE a.b.c: that value ('*' = the first key's), empty where missing.
json () { $PY -c "import json,sys; v=json.load(open(sys.argv[1]))
for k in sys.argv[2].split('.'): v=(next(iter(v.values()), '') if k == '*' else v.get(k, '')) if isinstance(v, dict) else ''
print(v)" "$1" "$2"; }
for s in $SCALES; do
  d="$OUT/x$s"
  mkdir -p "$d"
  /usr/bin/time -f "%e" -o "$d/sim.time" "$B/pcl_us_simulate" "$d" -phantom "$PHANTOM" -scale "$s" -seed "$SEED" -name sweep \
    -json "$d/sim.json" > "$d/sim.log" 2>&1
  sim_s=$(cat "$d/sim.time")
  "$B/pcl_mesh_topology" "$d/sweep_truth.ply" -json "$d/truth_topology.json" > /dev/null 2>&1
  area=$(json "$d/truth_topology.json" '*.area')
  truth_genus=$(json "$d/sim.json" expected_genus)
  for m in $METHODS; do
    args=(); [ "$m" = iso ] && args=(-method iso)
    mesh="$d/$m.ply"
    if /usr/bin/time -f "%e %M" -o "$d/$m.time" "$B/pcl_us_reconstruct" "$d/sweep.igs.mha" -config "$d/sweep_config.xml" "$mesh" \
         "${args[@]}" -json "$d/$m.json" > "$d/$m.log" 2>&1; then
      read -r wall kib < <(tail -1 "$d/$m.time")
      "$B/pcl_mesh_distance" "$mesh" "$d/sweep_truth.ply" -samples 100000 -repeats 1 > "$d/${m}_distance.txt" 2>/dev/null
      # AAD (exact point-to-triangle): the sampled CD-L1 of 100 000 points grows with the area (their spacing).
      aad=$(awk '$1=="AAD"{print $2}' "$d/${m}_distance.txt")
      t () { json "$d/$m.json" "timings.$1"; }
      printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t\n' "$s" "$m" "$area" \
        "$(json "$d/$m.json" input_cloud.frames_used)" "$(json "$d/$m.json" input_cloud.mask_points)" \
        "$(json "$d/$m.json" input_cloud.voxels)" "$sim_s" "$(t loading_s)" "$(t eq1_s)" "$(t voxelising_s)" \
        "$(t sampling_s)" "$(t training_s)" "$(t meshing_s)" "$wall" "$((kib / 1024))" "$aad" \
        "$(json "$d/$m.json" counts.components)" "$(json "$d/$m.json" counts.genus)" "$truth_genus" >> "$tsv"
    else
      err=$(grep -m1 'error' "$d/$m.log" | tr '\t' ' ' || true)
      printf '%s\t%s\t%s\t\t\t\t%s\t\t\t\t\t\t\t\t\t\t\t\t%s\t%s\n' "$s" "$m" "$area" "$sim_s" "$truth_genus" "$err" >> "$tsv"
    fi
    tail -1 "$tsv"
  done
done
$PY - "$tsv" "$OUT/scaling.png" <<'EOF'
import csv, math, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
rows = [r for r in csv.DictReader(open(sys.argv[1]), delimiter="\t") if r["wall_s"]]
fig, axes = plt.subplots(1, 2, figsize=(10, 4))
for ax, key, label in ((axes[0], "wall_s", "wall time, s"), (axes[1], "peak_mib", "peak memory, MiB")):
    for m in sorted({r["method"] for r in rows}):
        pts = [(float(r["area_mm2"]), float(r[key])) for r in rows if r["method"] == m]
        if not pts:
            continue
        xs, ys = zip(*sorted(pts))
        slope = ""
        if len(pts) >= 2:
            slope = (math.log(ys[-1]) - math.log(ys[0])) / (math.log(xs[-1]) - math.log(xs[0]))
            print(f"{m} {key}: slope {slope:.2f} against the area from {xs[0]:.0f} to {xs[-1]:.0f} mm^2")
            slope = f" (slope {slope:.2f})"
        ax.loglog(xs, ys, "o-", label=m + slope)
    ax.set_xlabel("truth surface area, mm²")
    ax.set_ylabel(label)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
print("Wrote", sys.argv[2])
EOF
echo "Wrote $tsv"
