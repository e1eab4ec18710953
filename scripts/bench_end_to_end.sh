#!/usr/bin/env bash
# End-to-end benchmark (never part of the tests): simulated sweeps with the simulator's default corruption over several
# phantoms → each method → wall time, peak memory, CD-L1 / HD / AAD to the ground truth, components and genus.
#
#   bash scripts/bench_end_to_end.sh                      # full: funsr and neural_pull at 15000 steps (hours on a CPU)
#   ITERS=600 NET="-hidden_layers 4 -hidden_width 128" bash scripts/bench_end_to_end.sh   # a quick look
#   METHODS="grid small_network iso" bash scripts/bench_end_to_end.sh      # the CPU presets side by side (~8 min on 2 cores)
#
# Environment: PHANTOMS (default "vertebra torus carotid atlas sacrum scapula": the genus-3 atlas with
# 3 mm arches, the 127 mm sacrum and the 133 mm scapula with its 2 mm blade), METHODS (default "grid small_network funsr neural_pull iso";
# scc_only gives funsr's mesh bit for bit at 72 % of its cost, see docs/changelog.md), ITERS (15000),
# NET (extra network flags, default none = the preset's 8x256), OUT (out/bench), SEED (1).
# Writes $OUT/results.md (a markdown table) and every mesh / JSON it made.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/pcl_us_reconstruct ] || bash scripts/build.sh
PHANTOMS=${PHANTOMS:-"vertebra torus carotid atlas sacrum scapula"}
METHODS=${METHODS:-"grid small_network funsr neural_pull iso"}
ITERS=${ITERS:-15000}
NET=${NET:-}
OUT=${OUT:-out/bench}
SEED=${SEED:-1}
B=${BUILD:-build}  # a copy of build/ lets long runs survive rebuilds
mkdir -p "$OUT"
table="$OUT/results.md"
{
  echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), commit $(git rev-parse --short HEAD 2>/dev/null || echo '?')"
  echo "Command: PHANTOMS=\"$PHANTOMS\" METHODS=\"$METHODS\" ITERS=$ITERS NET=\"$NET\" SEED=$SEED bash scripts/bench_end_to_end.sh"
  echo
  echo "| phantom | method | wall s | peak MiB | CD-L1 mm | HD mm | AAD mm | components | genus (truth) |"
  echo "|---|---|---|---|---|---|---|---|---|"
} > "$table"
for ph in $PHANTOMS; do
  d="$OUT/$ph"
  mkdir -p "$d"
  $B/pcl_us_simulate "$d" -phantom "$ph" -seed "$SEED" -json "$d/sim.json" 2>/dev/null
  truth_genus=$(grep -o '"expected_genus": [0-9-]*' "$d/sim.json" | awk '{print $2}')
  for m in $METHODS; do
    case $m in
      iso) args=(-method iso) ;;
      funsr) args=(-method neural -preset funsr -iterations "$ITERS" $NET) ;;
      small_network) args=(-method neural -preset small_network) ;;  # its own schedule, whatever ITERS says
      grid) args=(-method neural -preset grid) ;;  # likewise
      neural_pull) args=(-method neural_pull -iterations "$ITERS" $NET) ;;
      *) args=(-method neural -preset "$m" -iterations "$ITERS" $NET) ;;
    esac
    mesh="$d/${m}.ply"
    /usr/bin/time -f "%e %M" -o "$d/${m}.time" $B/pcl_us_reconstruct "$d/$ph.igs.mha" -config "$d/${ph}_config.xml" "$mesh" \
      "${args[@]}" -progress 1000 -json "$d/${m}.json" > "$d/${m}.log" 2>&1 || { echo "| $ph | $m | failed (see $d/${m}.log) | | | | | | |" >> "$table"; continue; }
    read -r wall kib < "$d/${m}.time"
    $B/pcl_mesh_distance "$mesh" "$d/${ph}_truth.ply" -samples 100000 -repeats 3 -json "$d/${m}_distance.json" > "$d/${m}_distance.txt" 2>/dev/null
    cd_l1=$(awk '$1=="CD-L1"{print $2}' "$d/${m}_distance.txt")
    hd=$(awk '$1=="HD"{print $2}' "$d/${m}_distance.txt")
    aad=$(awk '$1=="AAD"{print $2}' "$d/${m}_distance.txt")
    comps=$(grep -o '"components": [0-9]*' "$d/${m}.json" | head -1 | awk '{print $2}')
    genus=$(grep -o '"genus": [0-9-]*' "$d/${m}.json" | head -1 | awk '{print $2}')
    echo "| $ph | $m | $wall | $((kib / 1024)) | $cd_l1 | $hd | $aad | $comps | $genus ($truth_genus) |" | tee -a "$table"
  done
done
echo "Wrote $table"
