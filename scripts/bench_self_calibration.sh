#!/usr/bin/env bash
# Self-consistency calibration on a simulated multi-view sweep (never part of the tests): the written ImageToProbe has
# a known error; pcl_us_calibrate -mode self refines it; the mesh (small_network preset) is then compared with the truth for
# the reported, the refined and the true calibration.
#
#   bash scripts/bench_self_calibration.sh        # PHANTOM (vertebra), VIEWS, ERR (mm and deg, 1.5), CORRUPTION (default)
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/pcl_us_calibrate ] || bash scripts/build.sh
B=${BUILD:-build}
PHANTOM=${PHANTOM:-vertebra}
VIEWS=${VIEWS:-"0:30,90:-30,0:-30,90:30"}
ERR=${ERR:-1.5}
CORRUPTION=${CORRUPTION:-default}
OUT=${OUT:-out/bench_self}
mkdir -p "$OUT/wrong" "$OUT/true"
sim=(-phantom "$PHANTOM" -views "$VIEWS" -corruption "$CORRUPTION" -seed 3)
# The same seed draws the same masks and poses: only the written calibration differs.
$B/pcl_us_simulate "$OUT/wrong" "${sim[@]}" -calibration_error_mm "$ERR" -calibration_error_deg "$ERR" 2>/dev/null
$B/pcl_us_simulate "$OUT/true" "${sim[@]}" 2>/dev/null
seq="$OUT/wrong/$PHANTOM.igs.mha"
/usr/bin/time -f "%e s, %M KiB" $B/pcl_us_calibrate -mode self "$seq" -config "$OUT/wrong/${PHANTOM}_config.xml" \
  -o "$OUT/refined_config.xml" -json "$OUT/self.json" | tee "$OUT/self.txt"
echo "| calibration | corner error mm | CD-L1 mm | HD mm | components | genus |"
echo "|---|---|---|---|---|---|"
for c in wrong refined true; do
  case $c in
    wrong) cfg="$OUT/wrong/${PHANTOM}_config.xml" ;;
    refined) cfg="$OUT/refined_config.xml" ;;
    true) cfg="$OUT/true/${PHANTOM}_config.xml" ;;
  esac
  # -min_component: rolled views see far more of the image than the object; their speckle, left in, spans the
  # reconstruction box and the small_network preset makes spurious sheets there (measured: CD-L1 7.9 mm instead of 1.0).
  # -refine_poses off: the calibration alone (the pose refinement would take part of its error into the poses).
  $B/pcl_us_reconstruct "$seq" -config "$cfg" "$OUT/$c.ply" -min_component 50 -refine_poses off -preset small_network \
    -json "$OUT/$c.json" > "$OUT/$c.log" 2>&1
  $B/pcl_mesh_distance "$OUT/$c.ply" "$OUT/true/${PHANTOM}_truth.ply" -samples 100000 -repeats 1 > "$OUT/${c}_distance.txt" 2>/dev/null
  corner=$(python3 - "$cfg" "$OUT/true/${PHANTOM}_config.xml" "$seq" <<'PY'
import re, sys
def m(path):
    t = open(path).read()
    for tag in re.findall(r'<Transform[^>]*>', t):
        if 'From="Image"' in tag and 'To="Probe"' in tag:
            v = [float(x) for x in re.search(r'Matrix="([^"]*)"', tag).group(1).split()]
            return [v[0:4], v[4:8], v[8:12]]
head = open(sys.argv[3], 'rb').read(4096).decode('latin1')
w, h = [int(x) for x in re.search(r'DimSize = (\d+) (\d+)', head).groups()]
a, b = m(sys.argv[1]), m(sys.argv[2])
def ap(M, u, v): return [M[r][0]*u + M[r][1]*v + M[r][3] for r in range(3)]
print("%.3f" % max(sum((p - q) ** 2 for p, q in zip(ap(a, u, v), ap(b, u, v))) ** 0.5 for u in (0, w) for v in (0, h)))
PY
)
  cd_l1=$(awk '$1=="CD-L1"{print $2}' "$OUT/${c}_distance.txt")
  hd=$(awk '$1=="HD"{print $2}' "$OUT/${c}_distance.txt")
  comps=$(grep -o '"components": [0-9]*' "$OUT/$c.json" | head -1 | awk '{print $2}')
  genus=$(grep -o '"genus": [0-9-]*' "$OUT/$c.json" | head -1 | awk '{print $2}')
  echo "| $c | $corner | $cd_l1 | $hd | $comps | $genus |"
done | tee "$OUT/results.md"
