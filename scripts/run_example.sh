#!/usr/bin/env bash
# The main job on a built-in example: a synthetic volumetric cloud (an off-centre solid torus filled with points on a
# 0.7 mm lattice, as voxelised masks give) → pcl_neural_surface → evaluation against the analytic surface.
#
# REDUCED CONFIGURATION: the reference configuration (8×256 network, 15000 steps) takes about 1.5 h on 2 cores; until
# the CPU fast path lands this example trains a 4×128 network for 600 steps (about a minute on 2 cores).
# The freehand-ultrasound simulator (sweep → masks → cloud) replaces the synthetic cloud when it lands.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/pcl_neural_surface ] || bash scripts/build.sh
out=${1:-out/example}
mkdir -p "$out"
echo "== 1. example input: solid torus R=10 mm, r=4 mm, centre (30,-20,5) mm, 0.7 mm lattice"
awk 'BEGIN { R=10; r=4; h=0.7; n=int((R+r)/h)+2; m=int(r/h)+2;
  for (i=-n;i<=n;i++) for (j=-n;j<=n;j++) for (k=-m;k<=m;k++) {
    x=i*h; y=j*h; z=k*h; a=sqrt(x*x+y*y)-R;
    if (a*a+z*z <= r*r) printf "%.4f %.4f %.4f\n", x+30, y-20, z+5 } }' > "$out/torus_cloud.xyz"
echo "   $(wc -l < "$out/torus_cloud.xyz") points -> $out/torus_cloud.xyz"
echo "== 2. reconstruction (reduced configuration, see the header of this script)"
build/pcl_neural_surface "$out/torus_cloud.xyz" "$out/torus_mesh.obj" \
  -hidden_layers 4 -hidden_width 128 -batch 2000 -iterations 600 -warmup 60 -resolution 128 -progress 100 \
  -json "$out/reconstruction.json" -save_model "$out/torus_field.nsdf"
build/pcl_neural_surface -load_model "$out/torus_field.nsdf" "$out/torus_mesh.ply" -resolution 128 2>/dev/null
echo "== 3. evaluation against the analytic torus (vertex-to-surface distance, mm)"
awk 'BEGIN { R=10; r=4 } /^v / { x=$2-30; y=$3+20; z=$4-5; a=sqrt(x*x+y*y)-R; d=sqrt(a*a+z*z)-r; if (d<0) d=-d;
  s+=d; n++; if (d>mx) mx=d }
  END { printf "   vertices %d  mean |d| %.3f mm  max |d| %.3f mm\n", n, s/n, mx }' "$out/torus_mesh.obj" | tee "$out/evaluation.txt"
grep -E '"(components|genus|watertight|mesh_faces|training_s|meshing_s)"' "$out/reconstruction.json" | sed 's/^ */   /' | tee -a "$out/evaluation.txt"
echo "== outputs"
echo "   mesh (input frame, mm): $out/torus_mesh.ply and $out/torus_mesh.obj"
echo "   learned field:          $out/torus_field.nsdf"
echo "   report:                 $out/reconstruction.json, $out/evaluation.txt"
