#!/usr/bin/env bash
# Fingerprints of the meshes a refactor must not change: md5 of the default (grid) and ISO-surface meshes of four
# simulated phantoms (seed 1), -preset small_network (150 steps) on the vertebra and the default on a surface cloud (the torus's
# true mesh vertices), every learner on 1 thread. Run before and after a change and diff the outputs (about 2 min).
#
#   bash scripts/mesh_fingerprints.sh [BUILD_DIR] > before.txt;  ...;  bash scripts/mesh_fingerprints.sh > after.txt
set -euo pipefail
B=$(cd "${1:-build}" && pwd)
W=$(mktemp -d /tmp/pns_fingerprints_XXXX); trap 'rm -rf "$W"' EXIT
for p in vertebra torus carotid atlas_thin; do
  "$B/pcl_us_simulate" "$W/sim_$p" -phantom "$p" -seed 1 > /dev/null 2>&1
  s="$W/sim_$p/$p.igs.mha" c="$W/sim_$p/${p}_config.xml"
  "$B/pcl_us_reconstruct" "$s" -config "$c" "$W/${p}_grid.ply" -threads 1 > /dev/null 2>&1
  "$B/pcl_us_reconstruct" "$s" -config "$c" "$W/${p}_iso.ply" -method iso > /dev/null 2>&1
done
"$B/pcl_us_reconstruct" "$W/sim_vertebra/vertebra.igs.mha" -config "$W/sim_vertebra/vertebra_config.xml" \
  "$W/vertebra_small_network.ply" -preset small_network -iterations 150 -threads 1 > /dev/null 2>&1
"$B/pcl_neural_surface" "$W/sim_torus/torus_truth.ply" "$W/torus_surface_cloud.ply" -threads 1 > /dev/null 2>&1
cd "$W" && md5sum ./*.ply | sed 's| \./| |' | sort -k2
