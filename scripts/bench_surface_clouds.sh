#!/usr/bin/env bash
# Surface clouds (a benchmark, never a test): 30000 area-uniform points on the true surfaces of built-in phantoms with
# Gaussian noise per axis → the default pcl_neural_surface, and pcl::Poisson depth 8 with the true normals and with
# normals estimated from 20 neighbours (build/benchmarks/poisson_reference) → CD-L1 / HD95 against the truth, pieces /
# genus / watertight, seconds. Prints a Markdown table.
#
#   bash scripts/bench_surface_clouds.sh [BUILD_DIR]      (PHANTOMS="vertebra torus carotid", NOISE="0.1 0.5")
set -euo pipefail
B=$(cd "${1:-build}" && pwd); ROOT=$(cd "$(dirname "$0")/.." && pwd)
W=$(mktemp -d /tmp/pns_surface_XXXX); trap 'rm -rf "$W"' EXIT
echo "| phantom | noise mm | default: CD-L1 / HD95, pieces / genus / closed, s | Poisson, true normals | Poisson, estimated normals |"
echo "|---|---|---|---|---|"
for p in ${PHANTOMS:-vertebra torus carotid}; do
  "$B/pcl_us_simulate" "$W/$p" -phantom "$p" -seed 1 > /dev/null 2>&1
  T="$W/$p/${p}_truth.ply"
  for nz in ${NOISE:-0.1 0.5}; do
    python3 "$ROOT/scripts/sample_surface.py" "$T" 30000 "$nz" "$W/n.xyz" 11 n
    cut -d' ' -f1-3 "$W/n.xyz" > "$W/p.xyz"
    row="| $p | $nz"
    for m in default true estimated; do
      t0=$(date +%s.%N)
      case $m in
        default) "$B/pcl_neural_surface" "$W/p.xyz" "$W/m.ply" > /dev/null 2>&1 ;;
        true) "$B/benchmarks/poisson_reference" "$W/n.xyz" "$W/m.ply" > /dev/null 2>&1 ;;
        estimated) "$B/benchmarks/poisson_reference" "$W/p.xyz" "$W/m.ply" > /dev/null 2>&1 ;;
      esac
      t1=$(date +%s.%N)
      d=$("$B/pcl_mesh_distance" "$W/m.ply" "$T" 2>&1 | awk '/^CD-L1/ {c=$2} /^HD95/ {h=$2} END {printf "%s / %s", c, h}')
      t=$("$B/pcl_mesh_topology" "$W/m.ply" 2>/dev/null | awk 'NR == 2 {printf "%s / %s / %s", $4, $6, $8}')
      row="$row | $d, $t, $(printf '%.1f' "$(echo "$t1 - $t0" | bc)")"
    done
    echo "$row |"
  done
done
