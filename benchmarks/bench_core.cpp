// Speed of the core phases (never part of the tests). Run: build/benchmarks/bench_core
//   trainingStep/<preset>:    one optimisation step, batch 5000, for every preset (manual time: steps 2..N of a short run)
//   BM_QuerySampling:         74 000-point cloud → farthest-point downsampling to 20 000 + queries + nearest targets
//   BM_NearestTargets:        nearest-target precomputation alone (kd-tree), 430 000 queries into 20 000 points
//   BM_Meshing256:            coarse-to-fine marching cubes of the funsr network at 256 cells
//   BM_SurfaceDistance1M:     Chamfer/Hausdorff/AAD between 10⁶ and 10⁶ sampled points
//   freehandVertebra/<preset>: the README sweep → voxels → mesh by iso, grid or small_network (counter surface_s: the meshing phase alone)
#include "test_shapes.h"

#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/reconstruction/freehand_reconstruction.h>
#include <pcl_neural_sdf/simulation/sweep_simulator.h>
#include <pcl_neural_sdf/sdf/sdf_presets.h>
#include <pcl_neural_sdf/sdf/sdf_trainer.h>
#include <pcl_neural_sdf/sdf/query_sampling.h>
#include <pcl_neural_sdf/surface/neural_implicit_surface.h>

#include <benchmark/benchmark.h>

#include <chrono>

using namespace pcl_neural_sdf;

namespace
{
const PointMatrix &
torusCloud ()
{
  // A solid torus on a 0.4 mm lattice: about 74 000 points, above the reference's downsampling limit (60 000).
  static const PointMatrix m = test_shapes::toMatrix (*test_shapes::solidTorus (12, 4.5, 0.4, Eigen::Vector3d (30, -20, 5)));
  return m;
}

void
trainingStep (benchmark::State &state, const std::string &preset)
{
  SdfOptions o = SdfPresets::get (preset);
  const int steps = 6;
  o.schedule.iterations = steps;
  // 10 000 points: no downsampling, so the sampling stays short; the step cost does not depend on it.
  const PointMatrix cloud = torusCloud ().topRows (10000);
  for (auto _ : state)
  {
    using Clock = std::chrono::steady_clock;
    Clock::time_point first, last;
    SdfTrainer trainer (o);
    trainer.setProgressCallback (
        [&] (const TrainingProgress &p) {
          (p.iteration == 1 ? first : last) = Clock::now ();
          return true;
        },
        1);
    trainer.train (cloud);
    state.SetIterationTime (std::chrono::duration<double> (last - first).count () / (steps - 1));
  }
  state.counters["points"] = double (cloud.rows ());
}

void
BM_QuerySampling (benchmark::State &state)
{
  const SdfOptions o = SdfPresets::get ("funsr");  // the reference's sampling
  const PointMatrix cloud = UnitBoxNormalisation::fromPoints (torusCloud ()).toNormalised (torusCloud ());
  for (auto _ : state)
    benchmark::DoNotOptimize (QuerySampler (o).sample (cloud, 1));
  state.counters["points"] = double (cloud.rows ());
}

void
BM_NearestTargets (benchmark::State &state)
{
  const SdfOptions o = SdfPresets::get ("funsr");
  const PointMatrix cloud = UnitBoxNormalisation::fromPoints (torusCloud ()).toNormalised (torusCloud ());
  const PointMatrix centres = QuerySampler (o).downsample (cloud, 1);
  const QuerySamples s = QuerySampler (o).sample (cloud, 1);
  for (auto _ : state)
    benchmark::DoNotOptimize (nearestNeighbours (centres, s.queries));
  state.counters["queries"] = double (s.queries.rows ());
}

void
BM_Meshing256 (benchmark::State &state)
{
  // The funsr network (8×256) after 300 steps on the torus, meshed at 256 cells along the largest side.
  SdfOptions o = SdfPresets::get ("funsr");
  o.schedule.iterations = 300;
  o.schedule.warmup_iterations = 30;
  static const SdfField field = SdfTrainer (o).train (torusCloud ().topRows (20000));
  for (auto _ : state)
  {
    pcl::PolygonMesh mesh;
    SdfMesher::Report rep;
    meshField (field, o, mesh, &rep);
    state.counters["evaluations"] = double (rep.evaluations);
    state.counters["faces"] = double (mesh.polygons.size ());
  }
}
pcl::PolygonMesh
sphereMesh (double r)
{
  SdfMesher m;
  m.setResolution (200);
  pcl::PolygonMesh mesh;
  m.extract (
      [r] (const float *x, std::size_t n, float *out) {
        for (std::size_t i = 0; i < n; ++i)
          out[i] = std::sqrt (x[3 * i] * x[3 * i] + x[3 * i + 1] * x[3 * i + 1] + x[3 * i + 2] * x[3 * i + 2]) - float (r);
      },
      Eigen::Vector3d::Constant (-r - 2), Eigen::Vector3d::Constant (r + 2), mesh);
  return mesh;
}

void
BM_SurfaceDistance1M (benchmark::State &state)
{
  // 10⁶ area-uniform samples on each of two spheres (r = 20, 20.3 mm: a 0.3 mm error, ~160 k triangles each); one pass of the protocol
  // (repeats = 1): kd-tree nearest both ways + exact point-to-triangle distances both ways.
  static const pcl::PolygonMesh a = sphereMesh (20), b = sphereMesh (20.3);
  SurfaceDistanceOptions o;
  o.samples = 1000000;
  o.repeats = 1;
  for (auto _ : state)
  {
    const auto r = compareSurfaces (a, b, o);
    state.counters["cd_l1"] = r.full.cd_l1;
  }
}
} // namespace

/** The README's vertebra sweep through the library (FreehandReconstruction) → Eq. 1 → majority-vote voxels at 0.5 mm →
  * a mesh by the preset: "iso" (the ISO-surface), "grid" (the grid learner, the CPU default), "small_network" (the network). The grid learner's
  * target is the neural presets' reconstruction phase (sampling + training + meshing): ≤ 8 s on 2 cores. */
void
freehandVertebra (benchmark::State &state, const std::string &preset)
{
  const SimulatedSweep sw = simulateSweep (*Phantom::builtIn ("vertebra"), SweepSettings ());
  TrackedSequence seq = sw.sequence;
  for (auto &f : seq.frames)
  {
    f.transforms["ImageToProbe"] = sw.image_to_probe_reported;
    f.transform_ok["ImageToProbe"] = true;
  }
  const MaskSequence ms = makeMaskSequence (seq, "vertebra", MaskSequenceOptions ());
  for (auto _ : state)
  {
    FreehandReconstruction r;
    r.setOptions (FreehandReconstructionOptions::preset (preset));
    r.setInputSequence (ms);
    pcl::PolygonMesh mesh;
    r.reconstruct (mesh);
    const FreehandReport &rep = r.getReport ();
    state.counters["voxels"] = double (rep.voxels);
    state.counters["eq1_s"] = rep.seconds ("eq1");
    state.counters["voxelising_s"] = rep.seconds ("voxelising");
    state.counters["surface_s"] = rep.seconds (preset == "iso" ? "meshing" : "reconstruction");
  }
}

BENCHMARK_CAPTURE (freehandVertebra, iso, std::string ("iso"))->Unit (benchmark::kMillisecond)->Iterations (2);
BENCHMARK_CAPTURE (freehandVertebra, grid, std::string ("grid"))->Unit (benchmark::kMillisecond)->Iterations (2);
BENCHMARK_CAPTURE (freehandVertebra, small_network, std::string ("small_network"))->Unit (benchmark::kMillisecond)->Iterations (1);
BENCHMARK (BM_SurfaceDistance1M)->Unit (benchmark::kMillisecond)->Iterations (1);
BENCHMARK_CAPTURE (trainingStep, funsr, std::string ("funsr"))->UseManualTime ()->Unit (benchmark::kMillisecond)->Iterations (3);
BENCHMARK_CAPTURE (trainingStep, neural_pull, std::string ("neural_pull"))->UseManualTime ()->Unit (benchmark::kMillisecond)->Iterations (3);
BENCHMARK_CAPTURE (trainingStep, paper, std::string ("paper"))->UseManualTime ()->Unit (benchmark::kMillisecond)->Iterations (3);
BENCHMARK_CAPTURE (trainingStep, scc_only, std::string ("scc_only"))->UseManualTime ()->Unit (benchmark::kMillisecond)->Iterations (3);
BENCHMARK_CAPTURE (trainingStep, adl_only, std::string ("adl_only"))->UseManualTime ()->Unit (benchmark::kMillisecond)->Iterations (3);
BENCHMARK_CAPTURE (trainingStep, small_network, std::string ("small_network"))->UseManualTime ()->Unit (benchmark::kMillisecond)->Iterations (3);
BENCHMARK (BM_QuerySampling)->Unit (benchmark::kMillisecond)->Iterations (2);
BENCHMARK (BM_NearestTargets)->Unit (benchmark::kMillisecond)->Iterations (3);
BENCHMARK (BM_Meshing256)->Unit (benchmark::kMillisecond)->Iterations (1);
BENCHMARK_MAIN ();
