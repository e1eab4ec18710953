// End to end: an off-centre solid torus filled with points (a volumetric cloud) → mesh in the input frame.
#include "test_shapes.h"

#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/surface/neural_implicit_surface.h>

#include <gtest/gtest.h>

using namespace pcl_neural_sdf;

namespace
{
constexpr double kR = 10.0, kr = 4.0, kSpacing = 0.7;  // mm
const Eigen::Vector3d kCentre (30.0, -20.0, 5.0);

/** A small configuration of the method that runs in well under a minute on 2 cores. */
SdfOptions
smallOptions (const std::string &preset)
{
  SdfOptions o = SdfPresets::get (preset);
  o.network.hidden_layers = 4;
  o.network.hidden_width = 128;
  o.network.skip_layer = 2;
  o.discriminator.width = 64;
  o.schedule.batch_size = 2000;
  o.schedule.iterations = 600;
  o.schedule.warmup_iterations = 60;
  o.meshing.resolution = 96;
  o.seed = 2024;
  return o;
}

struct Result
{
  MeshTopology topo;
  double mean_error = 0, max_error = 0;
  Eigen::Vector3d lo, hi;
};

Result
reconstruct (const SdfOptions &options, TrainingReport *report = nullptr)
{
  const auto cloud = test_shapes::solidTorus (kR, kr, kSpacing, kCentre);
  pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
  nis.setOptions (options);
  nis.setInputCloud (cloud);
  pcl::PolygonMesh mesh;
  nis.reconstruct (mesh);
  if (report)
    *report = nis.getTrainingReport ();
  Result r;
  r.topo = computeMeshTopology (mesh);
  const auto v = test_shapes::meshVertices (mesh);
  r.lo = Eigen::Vector3d::Constant (1e9);
  r.hi = Eigen::Vector3d::Constant (-1e9);
  for (const auto &p : v)
  {
    const Eigen::Vector3d q (p.x, p.y, p.z);
    const double d = test_shapes::torusDistance (q, kR, kr, kCentre);
    r.mean_error += d / v.size ();
    r.max_error = std::max (r.max_error, d);
    r.lo = r.lo.cwiseMin (q);
    r.hi = r.hi.cwiseMax (q);
  }
  return r;
}

Result
reconstruct (const std::string &preset)
{
  return reconstruct (smallOptions (preset));
}
} // namespace

TEST (TorusEndToEnd, FunsrRecoversTopologyAndSurfaceInTheInputFrame)
{
  const Result r = reconstruct ("funsr");
  std::cout << "funsr: " << r.topo.summary () << "\n  mean error " << r.mean_error << " mm, max " << r.max_error
            << " mm\n";
  EXPECT_EQ (r.topo.components, 1u);
  EXPECT_EQ (r.topo.genus, 1);
  EXPECT_TRUE (r.topo.watertight);
  EXPECT_TRUE (r.topo.consistently_oriented);
  EXPECT_GT (r.topo.volume, 0.0);  // outward normals
  // In the input frame: the mesh's box is the torus's box (centre kCentre, half-extents R+r, R+r, r).
  const Eigen::Vector3d half (kR + kr, kR + kr, kr);
  EXPECT_LT (((r.lo + r.hi) / 2 - kCentre).norm (), 1.0);
  EXPECT_LT (((r.hi - r.lo) / 2 - half).cwiseAbs ().maxCoeff (), 1.5);
  // The cloud's outermost lattice points lie up to one spacing inside the true surface (on average about half of
  // it), and the pull loss puts the zero level set on them; the grid adds ≈ 0.1 mm. One lattice spacing on average
  // is therefore a faithful reconstruction of this cloud (measured 0.56 mm).
  EXPECT_LT (r.mean_error, kSpacing);
  // The farthest vertex depends on the BLAS thread count (OpenBLAS blocking): measured 2.46 mm with 1 thread,
  // under 2.1 mm with 2; a stray piece would be much farther.
  EXPECT_LT (r.max_error, 4 * kSpacing);
  // Volume 2π²Rr'²: between the tube radii r − spacing (2219 mm³) and r (3158 mm³); measured 2367 mm³.
  EXPECT_GT (r.topo.volume, 2 * M_PI * M_PI * kR * (kr - kSpacing) * (kr - kSpacing));
  EXPECT_LT (r.topo.volume, 2 * M_PI * M_PI * kR * kr * kr);
}

TEST (TorusEndToEnd, PullLossAloneIsWorse)
{
  // The paper's claim in small: without SCC (and ADL) the same configuration breaks the surface apart.
  // Seeded, so the outcome is fixed for this build; measured: 4 components, genus 2, mean error 1.37 mm.
  const Result np = reconstruct ("neural_pull");
  std::cout << "neural_pull: " << np.topo.summary () << "\n  mean error " << np.mean_error << " mm\n";
  EXPECT_TRUE (np.topo.components != 1 || np.topo.genus != 1);
  EXPECT_GT (np.mean_error, 1.5 * kSpacing);
}

/** A CPU preset exactly as a user gets it, nothing shrunk for the test: one closed genus-1 piece within the bounds
  * of the reference configuration above, after the preset's whole schedule. */
static TrainingReport
expectPresetRecoversTorus (const std::string &preset)
{
  TrainingReport rep;
  const Result r = reconstruct (SdfPresets::get (preset), &rep);
  std::cout << preset << ": " << r.topo.summary () << "\n  mean error " << r.mean_error << " mm, max " << r.max_error
            << " mm, " << rep.iterations_run << " iterations, " << rep.training_points << " training points\n";
  EXPECT_EQ (r.topo.components, 1u);
  EXPECT_EQ (r.topo.genus, 1);
  EXPECT_TRUE (r.topo.watertight);
  EXPECT_GT (r.topo.volume, 0.0);
  EXPECT_LT (r.mean_error, kSpacing);
  EXPECT_LT (r.max_error, 3 * kSpacing);
  EXPECT_EQ (rep.iterations_run, SdfPresets::get (preset).schedule.iterations);
  return rep;
}

TEST (TorusEndToEnd, SmallNetworkPresetAsIsRecoversTopologyAndSurface)
{
  expectPresetRecoversTorus ("small_network");  // the network on a CPU (the default's fallback)
}

TEST (TorusEndToEnd, GridPresetRecoversTopologyAndSurface)
{
  // The grid learner (no network): its warm start refined by the pull loss and SCC. It learns from the cloud's
  // boundary only: the torus's interior points are not targets.
  const TrainingReport rep = expectPresetRecoversTorus ("grid");
  EXPECT_LT (rep.training_points, rep.input_points);
}

TEST (TorusEndToEnd, SmallNetworkWithoutSccIsWorse)
{
  // The ablation switches act on the fast path too: without SCC its topology or accuracy breaks down.
  SdfOptions o = SdfPresets::get ("small_network");
  o.losses.use_scc = false;
  const Result r = reconstruct (o);
  std::cout << "small_network without SCC: " << r.topo.summary () << "\n  mean error " << r.mean_error << " mm\n";
  EXPECT_TRUE (r.topo.components != 1 || r.topo.genus != 1 || r.mean_error > kSpacing);
}

namespace
{
/** A 2 mm plate (4 voxels of 0.5 mm, 60 × 60) as a voxelised cloud: square through-holes of `small` voxels at four
  * places (where a majority vote thins a blade) and one of 14 voxels in the middle (a real hole). */
pcl::PointCloud<pcl::PointXYZ>::Ptr
holedPlate (int small)
{
  auto in_hole = [small] (int i, int j) {
    if (i >= 23 && i < 37 && j >= 23 && j < 37)
      return true;
    for (const int ci : {12, 47})
      for (const int cj : {12, 47})
        if (i >= ci - small / 2 && i < ci - small / 2 + small && j >= cj - small / 2 && j < cj - small / 2 + small)
          return true;
    return false;
  };
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 60; ++j)
      if (!in_hole (i, j))
        for (int k = 0; k < 4; ++k)
          cloud->push_back (pcl::PointXYZ (10.f + 0.5f * float (i), -5.f + 0.5f * float (j), 3.f + 0.5f * float (k)));
  return cloud;
}

MeshTopology
gridPlate (int small, double close)
{
  SdfOptions o = SdfPresets::get ("grid");
  o.grid.close = close;
  pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
  nis.setOptions (o);
  nis.setInputCloud (holedPlate (small));
  pcl::PolygonMesh mesh;
  nis.reconstruct (mesh);
  const MeshTopology t = computeMeshTopology (mesh);
  std::cout << "plate with " << small << "-voxel holes, closing " << close << ": " << t.summary () << "\n";
  return t;
}
} // namespace

TEST (GridPreset, ClosingBridgesAThinPlatesSmallHolesAndKeepsItsRealOnes)
{
  // The grid preset's closing of 2 spacings bridges 4-voxel holes in a 4-voxel plate (the scapula's blade where the
  // majority vote thins it; closing 1 leaves them open) and keeps holes of 6 voxels (3 mm) and 14: measured, closing 1
  // bridges up to 2 voxels, closing 2 up to 4.
  const double preset_close = SdfPresets::get ("grid").grid.close;
  const MeshTopology t = gridPlate (4, preset_close);
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (t.genus, 1);  // the 14-voxel hole alone
  EXPECT_TRUE (t.watertight);
  EXPECT_EQ (gridPlate (4, 1.0).genus, 5);
  EXPECT_EQ (gridPlate (6, preset_close).genus, 5);
}

TEST (GridPreset, UsesTheSmallerClosingWhereItKeepsTheTopology)
{
  // grid_close_min: the warm start closes by 1 spacing where that gives the same pieces and genus as closing 2, and
  // by 2 where 1 would leave the plate's 4-voxel holes open. Either way the 14-voxel hole stays.
  const SdfOptions o = SdfPresets::get ("grid");
  ASSERT_LT (o.grid.close_min, o.grid.close);
  auto run = [&o] (int small, double &close_used, std::string &choice) {
    pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
    nis.setOptions (o);
    nis.setInputCloud (holedPlate (small));
    pcl::PolygonMesh mesh;
    nis.reconstruct (mesh);
    close_used = nis.getTrainingReport ().grid_close_used;
    choice = nis.getTrainingReport ().grid_close_choice;
    return computeMeshTopology (mesh);
  };
  double used = 0;
  std::string choice;
  MeshTopology t = run (4, used, choice);
  EXPECT_EQ (used, o.grid.close) << choice;
  EXPECT_NE (choice.find ("genus 5"), std::string::npos) << choice;  // what closing 1 would have left
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (t.genus, 1);
  t = run (0, used, choice);  // no small holes: both closings agree
  EXPECT_EQ (used, o.grid.close_min) << choice;
  EXPECT_NE (choice.find ("the same topology"), std::string::npos) << choice;
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (t.genus, 1);
}
