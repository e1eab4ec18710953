#!/usr/bin/env bash
# The main job on a built-in example: a simulated freehand sweep over a vertebra-like phantom (PLUS sequence of
# masks + calibration, with the simulator's default ultrasound corruption and EM-like tracking noise)
#   → pcl_us_reconstruct (Eq. 1, 0.5 mm voxel grid, the neural method) and the ISO-surface baseline
#   → evaluation against the exact phantom surface (pcl_mesh_distance, pcl_mesh_topology).
#
# The neural method runs the CPU default, preset "grid" (the pull loss and SCC on a grid field, a few seconds on 2 cores;
# `-preset small_network`, a 4×128 network, under a minute; docs/benchmarks.md). The reference configuration (-preset funsr:
# 8×256, 15000 steps) takes over an hour on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
B=${PNS_BUILD:-build}  # scripts/check_sanitizers.sh runs it with PNS_BUILD=build-san
[ -x $B/pcl_us_reconstruct ] || bash scripts/build.sh
out=${1:-out/example}
mkdir -p "$out"
echo "== 1. simulated sweep (vertebra phantom, seed 1, default corruption)"
$B/pcl_us_simulate "$out" -phantom vertebra -seed 1
seq="$out/vertebra.igs.mha"; cfg="$out/vertebra_config.xml"; truth="$out/vertebra_truth.ply"
echo "== 2a. neural reconstruction (preset grid, the CPU default; see the header of this script)"
$B/pcl_us_reconstruct "$seq" -config "$cfg" "$out/vertebra_neural.ply" -method neural -progress 100 \
  -save_cloud "$out/vertebra_vpc.pcd" -save_model "$out/vertebra_field.nsdf" -json "$out/neural.json"
echo "== 2b. ISO-surface baseline"
$B/pcl_us_reconstruct "$seq" -config "$cfg" "$out/vertebra_iso.ply" -method iso -save_volume "$out/vertebra_occupancy.vti" \
  -json "$out/iso.json"
echo "== 3. evaluation against the true surface"
for m in neural iso; do
  echo "-- $m vs ground truth"
  $B/pcl_mesh_distance "$out/vertebra_$m.ply" "$truth" -samples 50000 -repeats 3 -json "$out/distance_$m.json" \
    -color "$out/vertebra_${m}_distance.ply" -vtp "$out/vertebra_${m}_distance.vtp" 2>/dev/null | tee "$out/distance_$m.txt"
done
$B/pcl_mesh_topology "$out/vertebra_neural.ply" "$out/vertebra_iso.ply" "$truth" | tee "$out/topology.txt"
$B/pcl_contour_overlap "$out/vertebra_neural.ply" "$seq" -config "$cfg" -json "$out/overlap_neural.json" | tee "$out/overlap_neural.txt"
echo "== 4. pictures"
$B/pcl_mesh_render "$out/vertebra_neural.ply" "$out/vertebra_neural.png" -gt "$truth" -title "neural (grid preset) vs truth" \
  || echo "   (no picture: rendering needs an X display or xvfb-run)"
echo "== outputs (tracker frame, mm)"
echo "   input:       $seq, $cfg (PLUS sequence + ImageToProbe), volumetric cloud $out/vertebra_vpc.pcd"
echo "   meshes:      $out/vertebra_neural.ply, $out/vertebra_iso.ply; truth $truth"
echo "   distances:   $out/vertebra_*_distance.ply (coloured, blue 0 -> red 2 mm), .vtp (Slicer/ParaView)"
echo "   reports:     $out/neural.json, $out/iso.json, $out/distance_*.json, $out/topology.txt, $out/overlap_neural.json"
echo "   picture:     $out/vertebra_neural.png"
echo "   field:       $out/vertebra_field.nsdf (re-mesh: build/pcl_neural_surface -load_model it out.ply -resolution 384)"
