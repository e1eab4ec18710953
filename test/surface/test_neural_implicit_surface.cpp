// pcl::NeuralImplicitSurface: determinism, progress, convergence, re-meshing, bad input.
#include "test_shapes.h"
#include "test_support.h"

#include <pcl_neural_sdf/mesh/memory_limit.h>
#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/sdf/sdf_trainer.h>
#include <pcl_neural_sdf/sdf/query_sampling.h>
#include <pcl_neural_sdf/simulation/phantom.h>
#include <pcl_neural_sdf/surface/neural_implicit_surface.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include <cstdio>
#include <fstream>
#include <set>

using namespace pcl_neural_sdf;
using namespace test_support;

TEST (Reconstruction, SameSeedSameMeshOtherSeedOtherMesh)
{
  auto cloud = test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (3, 4, 5));
  auto run = [&] (std::uint64_t seed) {
    pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
    SdfOptions o = tinyOptions ();
    o.seed = seed;
    nis.setOptions (o);
    nis.setInputCloud (cloud);
    pcl::PolygonMesh mesh;
    nis.reconstruct (mesh);
    return mesh;
  };
  const auto a = run (7), b = run (7), c = run (8);
  ASSERT_GT (a.polygons.size (), 0u);
  EXPECT_EQ (a.cloud.data, b.cloud.data);
  ASSERT_EQ (a.polygons.size (), b.polygons.size ());
  for (std::size_t i = 0; i < a.polygons.size (); ++i)
    ASSERT_EQ (a.polygons[i].vertices, b.polygons[i].vertices);
  EXPECT_NE (a.cloud.data, c.cloud.data);
}

TEST (Reconstruction, ProgressCallbackStopsEarlyAndStillMeshes)
{
  auto cloud = test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (0, 0, 0));
  pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
  SdfOptions o = tinyOptions ();
  o.schedule.iterations = 1000;
  nis.setOptions (o);
  std::vector<TrainingProgress> seen;
  nis.setProgressCallback (
      [&] (const TrainingProgress &p) {
        seen.push_back (p);
        return p.iteration < 30;
      },
      10);
  nis.setInputCloud (cloud);
  pcl::PolygonMesh mesh;
  nis.reconstruct (mesh);
  ASSERT_EQ (seen.size (), 3u);
  EXPECT_EQ (seen.back ().iteration, 30);
  EXPECT_EQ (seen.back ().iterations, 1000);
  EXPECT_GT (seen.back ().eta_s, 0.0);
  EXPECT_GT (seen.back ().loss_pull, 0.0);
  EXPECT_GT (seen.back ().loss_scc, 0.0);
  EXPECT_GT (seen.back ().learning_rate, 0.0);
  EXPECT_TRUE (nis.getTrainingReport ().stopped_early);
  EXPECT_EQ (nis.getTrainingReport ().iterations_run, 30);
  EXPECT_GT (mesh.polygons.size (), 0u);
}

TEST (Reconstruction, TrainingRunsOnOpenBlasNotAtlas)
{
  // libpcl-dev pulls in ATLAS and Debian's Ceres links ATLAS's libf77blas: in a process that loads either, LibTorch's
  // sgemm_ can bind to ATLAS, 3x slower. The library must not load them (calibration is a separate
  // library for this reason), and scripts/install_deps.sh points libblas.so.3 at OpenBLAS.
  auto cloud = test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (0, 0, 0));
  SdfOptions o = tinyOptions ();
  o.schedule.iterations = 2;
  SdfTrainer (o).train (test_shapes::toMatrix (*cloud));
  std::ifstream maps ("/proc/self/maps");
  std::string line;
  while (std::getline (maps, line))
  {
    EXPECT_EQ (line.find ("libatlas"), std::string::npos) << line;
    EXPECT_EQ (line.find ("libf77blas"), std::string::npos) << line;
  }
}

TEST (Reconstruction, ConvergenceDetectionEndsWithALinearDecay)
{
  // A huge tolerance: the first comparison after warm-up (2 windows) detects a plateau, then one more window of
  // linear decay to 0 and the end. Off (window 0), the whole schedule runs.
  auto cloud = test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (0, 0, 0));
  const PointMatrix m = test_shapes::toMatrix (*cloud);
  SdfOptions o = tinyOptions ();
  o.schedule.iterations = 400;
  o.schedule.warmup_iterations = 10;
  o.schedule.plateau_window = 20;
  o.schedule.plateau_tolerance = 10.0;
  SdfTrainer trainer (o);
  std::vector<TrainingProgress> seen;
  trainer.setProgressCallback (
      [&] (const TrainingProgress &p) {
        seen.push_back (p);
        return true;
      },
      1);
  TrainingReport rep;
  trainer.train (m, &rep);
  EXPECT_EQ (rep.converged_at, 10 + 2 * 20);
  EXPECT_EQ (rep.iterations_run, rep.converged_at + 20);
  EXPECT_FALSE (rep.stopped_early);
  ASSERT_EQ (int (seen.size ()), rep.iterations_run);
  EXPECT_EQ (seen.back ().iterations, rep.iterations_run);  // the plan shrank to the new end
  EXPECT_NEAR (seen.back ().learning_rate, seen[rep.converged_at - 1].learning_rate / 20, 1e-12);
  for (int i = rep.converged_at; i + 1 < rep.iterations_run; ++i)
    EXPECT_GT (seen[i].learning_rate, seen[i + 1].learning_rate);

  o.schedule.plateau_window = 0;
  trainer.setOptions (o);
  trainer.setProgressCallback (nullptr);
  trainer.train (m, &rep);
  EXPECT_EQ (rep.converged_at, 0);
  EXPECT_EQ (rep.iterations_run, 400);
}

TEST (Reconstruction, RemeshLoadedFieldWithoutTrainingAndOtherPointTypes)
{
  auto cloud = test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (0, 0, 0));
  pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
  nis.setOptions (tinyOptions ());
  nis.setInputCloud (cloud);
  pcl::PolygonMesh coarse, fine;
  nis.reconstruct (coarse);
  pcl::NeuralImplicitSurface<pcl::PointXYZ> remesh;
  remesh.setOptions (tinyOptions ());
  remesh.setResolution (48);
  remesh.setField (nis.getField ());
  remesh.setTrainingEnabled (false);
  remesh.setInputCloud (cloud);
  remesh.reconstruct (fine);
  EXPECT_EQ (remesh.getTrainingReport ().iterations_run, 0);
  EXPECT_GT (fine.polygons.size (), 2 * coarse.polygons.size ());

  // PointNormal input (normals ignored) and the points + polygons overload.
  pcl::PointCloud<pcl::PointNormal>::Ptr pn (new pcl::PointCloud<pcl::PointNormal>);
  for (const auto &p : *cloud)
  {
    pcl::PointNormal q;
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    q.normal_x = 1;
    pn->push_back (q);
  }
  pcl::NeuralImplicitSurface<pcl::PointNormal> nis_n;
  nis_n.setOptions (tinyOptions ());
  nis_n.setInputCloud (pn);
  pcl::PointCloud<pcl::PointNormal> verts;
  std::vector<pcl::Vertices> polys;
  nis_n.reconstruct (verts, polys);
  EXPECT_EQ (polys.size (), coarse.polygons.size ());
  EXPECT_EQ (verts.size (), test_shapes::meshVertices (coarse).size ());
  EXPECT_EQ (nis_n.getClassName (), "NeuralImplicitSurface");
}

TEST (Reconstruction, AMaximumCellRaisesTheMeshingResolutionOnlyWhereTheCellsWouldBeLarger)
{
  MeshingOptions m;  // 192 cells
  EXPECT_EQ (meshingResolution (m, 264.0), 192);  // off
  m.max_cell = 0.5;
  EXPECT_EQ (meshingResolution (m, 264.0), 528);  // a 240 mm bone's padded box at 0.5 mm voxels
  EXPECT_EQ (meshingResolution (m, 50.0), 192);   // never below the resolution
  m.max_cell = 1e-3;
  EXPECT_EQ (meshingResolution (m, 264.0), 2048);  // at most 2048
  m.max_cell = -1;
  EXPECT_THROW (m.validate (), std::invalid_argument);
  // Through the reconstructor: a remesh at a cell a tenth of the cloud's extent has more faces than at 8 cells.
  auto cloud = test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (0, 0, 0));
  pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
  SdfOptions o = tinyOptions ();
  o.meshing.resolution = 8;
  nis.setOptions (o);
  nis.setInputCloud (cloud);
  pcl::PolygonMesh coarse, fine;
  nis.reconstruct (coarse);
  o.meshing.max_cell = 0.2;  // the torus is 17 mm across: ~95 cells
  pcl::NeuralImplicitSurface<pcl::PointXYZ> remesh;
  remesh.setOptions (o);
  remesh.setField (nis.getField ());
  remesh.setTrainingEnabled (false);
  remesh.setInputCloud (cloud);
  remesh.reconstruct (fine);
  EXPECT_GT (fine.polygons.size (), 10 * coarse.polygons.size ());
}

TEST (Reconstruction, BadInputIsAClearError)
{
  pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
  nis.setOptions (tinyOptions ());
  pcl::PolygonMesh mesh;
  auto expectError = [&] (pcl::PointCloud<pcl::PointXYZ>::Ptr c, const std::string &needle) {
    nis.setInputCloud (c);
    try
    {
      nis.reconstruct (mesh);
      if (!c->empty ())
        FAIL () << "no error for: " << needle;
    }
    catch (const ReconstructionError &e)
    {
      EXPECT_NE (std::string (e.what ()).find (needle), std::string::npos) << e.what ();
    }
  };
  // PCL's initCompute refuses an empty cloud without throwing: the mesh stays empty.
  pcl::PointCloud<pcl::PointXYZ>::Ptr empty (new pcl::PointCloud<pcl::PointXYZ>);
  expectError (empty, "empty");
  EXPECT_TRUE (mesh.polygons.empty ());
  auto nan = test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (0, 0, 0));
  (*nan)[5].y = std::numeric_limits<float>::quiet_NaN ();
  expectError (nan, "non-finite");
  pcl::PointCloud<pcl::PointXYZ>::Ptr few (new pcl::PointCloud<pcl::PointXYZ>);
  for (int i = 0; i < 5; ++i)
    few->push_back (pcl::PointXYZ (i, i * i, i * i * i));
  expectError (few, "knn_k");
  // Clouds no closed surface can be fitted to are refused before a grid is sized from their box.
  auto flat = test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (0, 0, 0));
  for (auto &p : *flat)
    p.z = 3;
  expectError (flat, "lie in one plane");
  auto line = test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (0, 0, 0));
  for (auto &p : *line)
    p.y = p.z = 0;
  expectError (line, "lie on one line");
  auto far = test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (0, 0, 0));
  far->push_back (pcl::PointXYZ (1e30f, 1e30f, 1e30f));
  far->push_back (pcl::PointXYZ (-1e30f, -1e30f, -1e30f));
  expectError (far, "2 of " + std::to_string (far->size ()) + " points lie far outside the others");
  nis.setDevice ("tpu");
  expectError (test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (0, 0, 0)), "unknown device");
}

TEST (Reconstruction, AnOpenScanWithoutNormalsIsLearnedByTheGridFromEstimatedNormalsAndTrimmed)
{
  // On a CPU the default (preset auto) is the grid field. A cloud without an inside and without normals (a scan of a
  // dome) gets normals estimated from its points, consistently signed, and the grid's start from their tangent planes;
  // the closed blob around it is cut back to the data: an open mesh over the dome, on the sphere.
  ASSERT_EQ (SdfPresets::resolve ("auto", "cpu"), "grid");
  pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
  EXPECT_EQ (nis.getOptions ().field, FieldType::Grid);
  nis.setInputCloud (test_shapes::openHemisphere (10.0, 4000));
  pcl::PolygonMesh mesh;
  nis.reconstruct (mesh);
  EXPECT_TRUE (nis.getFallbackReason ().empty ()) << nis.getFallbackReason ();
  EXPECT_EQ (nis.getOptionsUsed ().field, FieldType::Grid);
  EXPECT_EQ (nis.getTrainingReport ().cloud_kind, "oriented");
  EXPECT_TRUE (nis.getTrainingReport ().normals_estimated);
  EXPECT_GT (nis.getTrimReport ().faces_removed, 0u);
  const MeshTopology t = computeMeshTopology (mesh);
  EXPECT_GT (t.boundary_edges, 0u);
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (t.non_manifold_vertices, 0u);  // the cut leaves a manifold with boundary
  double worst = 0, lowest = 1e9;
  for (const auto &v : test_shapes::meshVertices (mesh))
  {
    worst = std::max (worst, std::fabs (double (v.getVector3fMap ().norm ()) - 10.0));
    lowest = std::min (lowest, double (v.z));
  }
  EXPECT_LT (worst, 0.3);     // on the sphere (point spacing ~0.28)
  EXPECT_GT (lowest, -1.5);   // no lower half invented (the rim runs on by less than the trim distance, 3 spacings)
}

TEST (Reconstruction, ANoisyOpenScanIsNotTakenForASolidSlab)
{
  // The dome with noise near its point spacing: closed, its points make a slab that holds them, as a solid's voxels
  // do (it was read so: 47 closed pieces around the slab). They are samples, not a lattice, and their estimated normals
  // agree on one side: an open scan, learned from its tangent planes and trimmed — one open piece on the sphere.
  auto dome = test_shapes::openHemisphere (10.0, 6000);
  std::mt19937 rng (3);
  std::normal_distribution<float> noise (0.0f, 0.25f);
  for (auto &p : *dome)
    p.getVector3fMap () += Eigen::Vector3f (noise (rng), noise (rng), noise (rng));
  pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
  nis.setThreads (1);
  nis.setInputCloud (dome);
  pcl::PolygonMesh mesh;
  nis.reconstruct (mesh);
  EXPECT_EQ (nis.getTrainingReport ().cloud_kind, "oriented");
  EXPECT_TRUE (nis.getTrainingReport ().normals_estimated);
  const MeshTopology t = computeMeshTopology (mesh);
  EXPECT_EQ (t.components, 1u);
  EXPECT_GT (t.boundary_edges, 0u);
  double mean = 0;
  const auto v = test_shapes::meshVertices (mesh);
  for (const auto &p : v)
    mean += std::fabs (double (p.getVector3fMap ().norm ()) - 10.0) / double (v.size ());
  EXPECT_LT (mean, 0.15);
  // A solid's voxels (a lattice) stay a solid.
  nis.setInputCloud (test_shapes::solidTorus (6.0, 2.5, 0.5, Eigen::Vector3d::Zero ()));
  nis.reconstruct (mesh);
  EXPECT_EQ (nis.getTrainingReport ().cloud_kind, "volumetric");
  EXPECT_TRUE (computeMeshTopology (mesh).watertight);
}

TEST (Reconstruction, AutoFallsBackToANetworkWhereTheGridsReadingEnclosesNothing)
{
  // Asked to read a cloud as a closed surface (or a solid), the grid has no start for an open dome; auto's fallback
  // options (preset small_network; here a tiny network) learn it, and the reason is kept. Asked for by name, the grid
  // is an error instead.
  EXPECT_EQ (SdfPresets::fallback ("auto", "cpu"), "small_network");
  EXPECT_EQ (SdfPresets::fallback ("auto", "cuda"), "");
  pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
  ASSERT_TRUE (nis.hasFallbackOptions ());
  nis.setFallbackOptions (tinyOptions ());
  GridOptions grid = nis.getGridOptions ();
  grid.cloud_kind = CloudKind::Surface;
  nis.setGridOptions (grid);
  nis.setInputCloud (test_shapes::openHemisphere (10.0, 4000));
  pcl::PolygonMesh mesh;
  nis.reconstruct (mesh);
  EXPECT_FALSE (mesh.polygons.empty ());
  EXPECT_NE (nis.getFallbackReason ().find ("encloses no volume"), std::string::npos) << nis.getFallbackReason ();
  EXPECT_EQ (nis.getOptionsUsed ().field, FieldType::Mlp);
  EXPECT_EQ (nis.getOptionsUsed ().network.hidden_width, tinyOptions ().network.hidden_width);
  // An open scan's closed blob is cut back to the data: an open mesh over the dome, nothing far from its points.
  EXPECT_GT (nis.getTrimReport ().faces_removed, 0u);
  EXPECT_GT (nis.getTrimReport ().faces_kept, 0u);
  EXPECT_GT (computeMeshTopology (mesh).boundary_edges, 0u);

  // A solid: the grid itself, no fallback.
  nis.setInputCloud (test_shapes::solidTorus (6.0, 2.5, 0.5, Eigen::Vector3d::Zero ()));
  grid.cloud_kind = CloudKind::Automatic;
  nis.setGridOptions (grid);
  nis.reconstruct (mesh);
  EXPECT_TRUE (nis.getFallbackReason ().empty ());
  EXPECT_EQ (nis.getOptionsUsed ().field, FieldType::Grid);
  EXPECT_EQ (computeMeshTopology (mesh).genus, 1);

  // The grid by name (setPreset / setOptions drop the fallback): the open dome read as a surface is a clear error.
  nis.setPreset ("grid");
  EXPECT_FALSE (nis.hasFallbackOptions ());
  grid = nis.getGridOptions ();
  grid.cloud_kind = CloudKind::Surface;
  nis.setGridOptions (grid);
  nis.setInputCloud (test_shapes::openHemisphere (10.0, 4000));
  try
  {
    nis.reconstruct (mesh);
    ADD_FAILURE () << "no error";
  }
  catch (const ReconstructionError &e)
  {
    EXPECT_NE (std::string (e.what ()).find ("encloses no volume"), std::string::npos) << e.what ();
  }
}

TEST (Reconstruction, TheDefaultIsTheSameAtAnyScale)
{
  // The grid learner works in the cloud's own units through the normalisation: a cloud in metres or in nanometres is
  // the same surface, scaled (a cloud scaled by 1e-30 once gave a mesh of zeros).
  const auto meshAt = [] (float scale) {
    auto cloud = test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (0, 0, 0));
    for (auto &p : *cloud)
      p.getVector3fMap () *= scale;
    pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
    nis.setInputCloud (cloud);
    pcl::PolygonMesh mesh;
    nis.reconstruct (mesh);
    return mesh;
  };
  const auto extent = [] (const pcl::PolygonMesh &m) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant (1e300), hi = -lo;
    for (const auto &p : test_shapes::meshVertices (m))
    {
      lo = lo.cwiseMin (p.getVector3fMap ().cast<double> ());
      hi = hi.cwiseMax (p.getVector3fMap ().cast<double> ());
    }
    return Eigen::Vector3d (hi - lo);
  };
  const pcl::PolygonMesh unit = meshAt (1.f);
  ASSERT_GT (unit.polygons.size (), 100u);
  for (float scale : {1e-30f, 1e-3f, 1e4f})
  {
    const pcl::PolygonMesh m = meshAt (scale);
    EXPECT_NEAR (double (m.polygons.size ()), double (unit.polygons.size ()), 0.01 * unit.polygons.size ()) << scale;
    const Eigen::Vector3d e = extent (m) / double (scale), e1 = extent (unit);
    EXPECT_LT ((e - e1).cwiseAbs ().maxCoeff (), 0.01 * e1.maxCoeff ()) << scale << ": " << e.transpose ();
  }
}

TEST (Reconstruction, AGridAboveTheMemoryLimitIsRefusedWithItsEstimate)
{
  const double limit = memoryLimit ();
  EXPECT_GT (limit, 1e8) << "the default is most of the machine's memory";
  setMemoryLimit (1e5);
  pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
  nis.setInputCloud (test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (0, 0, 0)));
  pcl::PolygonMesh mesh;
  try
  {
    nis.reconstruct (mesh);
    ADD_FAILURE () << "a grid over 100 kB was allocated";
  }
  catch (const ReconstructionError &e)
  {
    EXPECT_NE (std::string (e.what ()).find ("GB, more than the memory limit of 0.0001 GB"), std::string::npos) << e.what ();
  }
  setMemoryLimit (limit);
  EXPECT_THROW (setMemoryLimit (0), std::invalid_argument);
  nis.reconstruct (mesh);
  EXPECT_GT (mesh.polygons.size (), 0u);
}

TEST (Reconstruction, ASurfaceCloudIsMeshedThroughTheMiddleOfItsPoints)
{
  // Points on closed surfaces with noise (a scan, not voxels): the default reads them as a surface — the warm start
  // is the mid-surface of a shell around the points — so the mesh runs through their middle, in one piece of the
  // right genus, without falling back to a network. Read as a solid it sits on the noisy points' outer side.
  std::mt19937 rng (7);
  std::normal_distribution<float> noise (0.f, 0.2f);
  std::uniform_real_distribution<float> unit (0.f, 1.f);
  pcl::PointCloud<pcl::PointXYZ>::Ptr sphere (new pcl::PointCloud<pcl::PointXYZ>), torus (new pcl::PointCloud<pcl::PointXYZ>);
  const float kPi = 3.14159265f, R = 10.f, r = 3.5f;
  while (sphere->size () < 20000)
  {
    const float z = 2 * unit (rng) - 1, phi = 2 * kPi * unit (rng), s = std::sqrt (1 - z * z);
    sphere->push_back (pcl::PointXYZ (12 * s * std::cos (phi) + noise (rng), 12 * s * std::sin (phi) + noise (rng),
                                      12 * z + noise (rng)));
  }
  while (torus->size () < 20000)
  {
    const float u = 2 * kPi * unit (rng), v = 2 * kPi * unit (rng);
    if (unit (rng) > (R + r * std::cos (v)) / (R + r))  // area-uniform
      continue;
    torus->push_back (pcl::PointXYZ ((R + r * std::cos (v)) * std::cos (u) + noise (rng),
                                     (R + r * std::cos (v)) * std::sin (u) + noise (rng), r * std::sin (v) + noise (rng)));
  }
  const auto sphereError = [] (const pcl::PolygonMesh &m) {  // mean signed distance of the vertices to the sphere
    double sum = 0;
    const auto v = test_shapes::meshVertices (m);
    for (const auto &p : v)
      sum += double (p.getVector3fMap ().norm ()) - 12.0;
    return sum / double (v.size ());
  };
  const auto torusError = [&] (const pcl::PolygonMesh &m) {
    double sum = 0;
    const auto v = test_shapes::meshVertices (m);
    for (const auto &p : v)
      sum += std::fabs (std::hypot (std::hypot (double (p.x), double (p.y)) - R, double (p.z)) - r);
    return sum / double (v.size ());
  };
  pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
  pcl::PolygonMesh mesh;
  nis.setInputCloud (sphere);
  nis.reconstruct (mesh);
  EXPECT_TRUE (nis.getFallbackReason ().empty ()) << nis.getFallbackReason ();
  EXPECT_EQ (nis.getTrainingReport ().cloud_kind, "surface");
  const MeshTopology ts = computeMeshTopology (mesh);
  EXPECT_EQ (ts.components, 1u);
  EXPECT_EQ (ts.genus, 0);
  // A surface cloud's mesh is projected onto its points: it trains GridOptions::surface_iterations steps, not 400.
  EXPECT_EQ (nis.getTrainingReport ().iterations_run, nis.getOptions ().grid.surface_iterations);
  EXPECT_LT (nis.getOptions ().grid.surface_iterations, nis.getOptions ().schedule.iterations);
  const double surface_bias = sphereError (mesh);
  EXPECT_LT (std::fabs (surface_bias), 0.05) << "mean signed error " << surface_bias << " mm";

  nis.setInputCloud (torus);
  nis.reconstruct (mesh);
  EXPECT_EQ (nis.getTrainingReport ().cloud_kind, "surface");
  const MeshTopology tt = computeMeshTopology (mesh);
  EXPECT_EQ (tt.components, 1u);
  EXPECT_EQ (tt.genus, 1);
  EXPECT_LT (torusError (mesh), 0.1) << "mean |error|";
  // The mesh was moved onto the points' surface (the grid is trilinear over a point spacing); without that step the
  // same field's mesh is farther off, in the same pieces and genus.
  const auto &pr = nis.getProjectionReport ();
  EXPECT_GT (pr.vertices_moved, pr.vertices_kept * 10);
  EXPECT_NEAR (pr.noise, 0.2, 0.05) << "the noise along the normal";
  const double projected = torusError (mesh);
  SdfOptions unprojected = nis.getOptions ();
  unprojected.meshing.project = ProjectionMode::Off;
  pcl::NeuralImplicitSurface<pcl::PointXYZ> off;
  off.setOptions (unprojected);
  off.setInputCloud (torus);
  pcl::PolygonMesh field_mesh;
  off.reconstruct (field_mesh);
  EXPECT_EQ (off.getProjectionReport ().vertices_moved, 0u);
  EXPECT_LT (projected, 0.8 * torusError (field_mesh));
  EXPECT_EQ (computeMeshTopology (field_mesh).genus, 1);

  // Told it is a solid, the shell of noisy points is the object: its surface lies outside the points.
  SdfOptions o = nis.getOptions ();
  o.grid.cloud_kind = CloudKind::Volumetric;
  nis.setOptions (o);
  nis.setInputCloud (sphere);
  nis.reconstruct (mesh);
  EXPECT_EQ (nis.getTrainingReport ().cloud_kind, "volumetric");
  EXPECT_EQ (nis.getProjectionReport ().vertices_moved, 0u) << "a solid's voxels are not a surface to project onto";
  EXPECT_EQ (nis.getTrainingReport ().iterations_run, nis.getOptions ().schedule.iterations);
  EXPECT_GT (sphereError (mesh), surface_bias + 0.1) << "read as a solid, the surface should sit outside";
}

TEST (Reconstruction, AThinPlatesTwoFacesAreKeptApartByTheirNormals)
{
  // A 50 × 35 × 1.5 mm plate of 10 000 points: a closing of the point spacing merges its faces into one slab with holes
  // (it was read so: genus 22 noise-free, a crumpled mid-sheet at 0.1 mm). Clean, or with noise the faces' normals
  // still tell apart, it is read from its estimated normals: a closed piece of genus 0 on the plate, with all but a
  // stray bubble at the rim of the faces (one sampling of four at 10 000 points has one).
  const Eigen::Vector3d half (25, 17.5, 0.75);
  for (const double sigma : {0.0, 0.1})
  {
    pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
    nis.setThreads (1);
    nis.setInputCloud (test_shapes::boxSurface (half, 10000, sigma, 11));
    pcl::PolygonMesh mesh;
    nis.reconstruct (mesh);
    EXPECT_EQ (nis.getTrainingReport ().cloud_kind, "oriented") << "noise " << sigma;
    EXPECT_TRUE (nis.getTrainingReport ().normals_estimated);
    EXPECT_LT (nis.getTrainingReport ().noise_spacings, 0.6) << "noise " << sigma;
    const MeshTopology t = computeMeshTopology (mesh);
    EXPECT_TRUE (t.watertight) << "noise " << sigma;
    ASSERT_GE (t.components, 1u);
    const auto largest = std::max_element (t.component_faces.begin (), t.component_faces.end ()) - t.component_faces.begin ();
    EXPECT_GT (double (t.component_faces[std::size_t (largest)]), 0.98 * double (t.faces)) << "noise " << sigma;
    EXPECT_EQ (t.component_genus[std::size_t (largest)], 0) << "noise " << sigma;
    double mean = 0;
    const auto v = test_shapes::meshVertices (mesh);
    for (const auto &p : v)
      mean += test_shapes::boxDistance (p.getVector3fMap ().cast<double> (), half) / double (v.size ());
    EXPECT_LT (mean, sigma > 0 ? 0.06 : 0.03) << "noise " << sigma;
  }
}

TEST (Reconstruction, ANoisyScanClosedIntoASolidIsMeshedThroughItsPointsAndKeepsItsThinParts)
{
  // 10 000 points with 0.5 mm of noise. On the carotid's narrow tubes no shell's mid-surface closes: the closing's solid
  // holds the points and its surface ran along their outer side (0.73 mm off). On the atlas the shell's mid-surface
  // closes round the lateral masses but drops the thin arches (3 pieces, genus 1). Both now start from the closing's
  // solid with its level moved in to the points' median, and are projected onto the points.
  for (const char *name : {"carotid", "atlas"})
  {
    const auto phantom = Phantom::builtIn (name);
    const PointMatrix clean = sampleSurface (phantom->groundTruthMesh (0.5), 10000, 11);
    std::mt19937 rng (12);
    std::normal_distribution<float> noise (0.f, 0.5f);
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
    for (Eigen::Index i = 0; i < clean.rows (); ++i)
      cloud->push_back (pcl::PointXYZ (clean (i, 0) + noise (rng), clean (i, 1) + noise (rng), clean (i, 2) + noise (rng)));
    pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
    nis.setThreads (1);
    nis.setInputCloud (cloud);
    pcl::PolygonMesh mesh;
    nis.reconstruct (mesh);
    const TrainingReport &r = nis.getTrainingReport ();
    EXPECT_EQ (r.cloud_kind, "surface") << name;
    EXPECT_EQ (r.shell_radius, 0.0) << name << ": the closing's solid, not a shell's mid-surface";
    EXPECT_GT (r.level_shift, 0.5) << name;
    EXPECT_GT (nis.getProjectionReport ().vertices_moved, 0u) << name;
    const MeshTopology t = computeMeshTopology (mesh);
    EXPECT_EQ (t.components, 1u) << name;
    EXPECT_EQ (t.genus, phantom->expectedGenus ()) << name;
    double mean = 0;
    const auto v = test_shapes::meshVertices (mesh);
    for (const auto &p : v)
      mean += std::fabs (phantom->sdf (p.getVector3fMap ().cast<double> ())) / double (v.size ());
    EXPECT_LT (mean, 0.3) << name << ": mean |distance| of the vertices to the phantom";
  }
}

namespace
{
/** Points on the torus (ring R, tube r, axis z) with their outward normals, deterministic. */
pcl::PointCloud<pcl::PointNormal>::Ptr
orientedTorus (double R, double r, int n_ring, int n_tube)
{
  pcl::PointCloud<pcl::PointNormal>::Ptr cloud (new pcl::PointCloud<pcl::PointNormal>);
  for (int i = 0; i < n_ring; ++i)
    for (int j = 0; j < n_tube; ++j)
    {
      const double u = 2 * M_PI * (i + 0.5 * (j % 2)) / n_ring, v = 2 * M_PI * j / n_tube;
      pcl::PointNormal p;
      p.normal_x = float (std::cos (v) * std::cos (u));
      p.normal_y = float (std::cos (v) * std::sin (u));
      p.normal_z = float (std::sin (v));
      p.x = float ((R + r * std::cos (v)) * std::cos (u));
      p.y = float ((R + r * std::cos (v)) * std::sin (u));
      p.z = float (r * std::sin (v));
      cloud->push_back (p);
    }
  return cloud;
}
} // namespace

TEST (Reconstruction, NormalsGiveTheGridItsSignSoAnOpenScanIsLearnedWithoutTheNetwork)
{
  // The dome of the tests above, with its normals: the start is the tangent planes of the nearest points (the given
  // normals, not estimated ones), no fallback is needed, and the mesh is trimmed to an open dome on the sphere.
  const auto xyz = test_shapes::openHemisphere (10.0, 6000);
  pcl::PointCloud<pcl::PointNormal>::Ptr dome (new pcl::PointCloud<pcl::PointNormal>);
  for (const auto &q : *xyz)
  {
    pcl::PointNormal p;
    p.x = q.x, p.y = q.y, p.z = q.z;
    p.normal_x = 2 * q.x, p.normal_y = 2 * q.y, p.normal_z = 2 * q.z;  // any length but zero
    dome->push_back (p);
  }
  pcl::NeuralImplicitSurface<pcl::PointNormal> nis;
  nis.setThreads (1);
  nis.setInputCloud (dome);
  pcl::PolygonMesh mesh;
  nis.reconstruct (mesh);
  EXPECT_TRUE (nis.getFallbackReason ().empty ()) << nis.getFallbackReason ();
  EXPECT_EQ (nis.getTrainingReport ().cloud_kind, "oriented");
  EXPECT_FALSE (nis.getTrainingReport ().normals_estimated);
  EXPECT_EQ (nis.getOptionsUsed ().field, FieldType::Grid);
  EXPECT_GT (nis.getTrimReport ().faces_removed, 0u);
  const MeshTopology topo = computeMeshTopology (mesh);
  EXPECT_EQ (topo.components, 1u);
  EXPECT_GT (topo.boundary_edges, 0u);
  double worst = 0, mean = 0;
  const auto v = test_shapes::meshVertices (mesh);
  for (const auto &p : v)
  {
    const double e = std::fabs (p.getVector3fMap ().cast<double> ().norm () - 10.0);
    worst = std::max (worst, e);
    mean += e / double (v.size ());
  }
  std::printf ("dome with normals: %zu faces, %zu trimmed, |r - 10| mean %.3f max %.3f\n", mesh.polygons.size (),
               nis.getTrimReport ().faces_removed, mean, worst);
  EXPECT_LT (mean, 0.1);
  EXPECT_LT (worst, 0.8);

  // Ignored when asked: the grid estimates them from the points instead.
  nis.setUseNormals (false);
  nis.reconstruct (mesh);
  EXPECT_EQ (nis.getTrainingReport ().cloud_kind, "oriented");
  EXPECT_TRUE (nis.getTrainingReport ().normals_estimated);
  EXPECT_GT (computeMeshTopology (mesh).boundary_edges, 0u);
}

TEST (Reconstruction, AClosedOrientedScanStaysWatertightWithItsGenus)
{
  // A closed scan is read from its points as without normals; asked to, from the normals; both closed, genus 1.
  pcl::NeuralImplicitSurface<pcl::PointNormal> nis;
  nis.setThreads (1);
  nis.setInputCloud (orientedTorus (12.0, 4.0, 180, 60));
  pcl::PolygonMesh mesh;
  nis.reconstruct (mesh);
  EXPECT_EQ (nis.getTrainingReport ().cloud_kind, "surface");
  EXPECT_TRUE (computeMeshTopology (mesh).watertight);
  GridOptions g = nis.getGridOptions ();
  g.cloud_kind = CloudKind::Oriented;
  nis.setGridOptions (g);
  nis.reconstruct (mesh);
  EXPECT_EQ (nis.getTrainingReport ().cloud_kind, "oriented");
  EXPECT_EQ (nis.getTrimReport ().faces_removed, 0u);
  const MeshTopology topo = computeMeshTopology (mesh);
  EXPECT_TRUE (topo.watertight);
  EXPECT_EQ (topo.components, 1u);
  EXPECT_EQ (topo.genus, 1);
  double mean = 0;
  const auto v = test_shapes::meshVertices (mesh);
  for (const auto &p : v)
    mean += test_shapes::torusDistance (p.getVector3fMap ().cast<double> (), 12.0, 4.0, Eigen::Vector3d::Zero ()) /
            double (v.size ());
  EXPECT_LT (mean, 0.1);
}

TEST (Reconstruction, AZeroNormalIsRefusedWithTheCount)
{
  auto cloud = orientedTorus (12.0, 4.0, 60, 20);
  (*cloud)[3].normal_x = (*cloud)[3].normal_y = (*cloud)[3].normal_z = 0;
  (*cloud)[7].normal_x = std::nanf ("");
  pcl::NeuralImplicitSurface<pcl::PointNormal> nis;
  nis.setInputCloud (cloud);
  pcl::PolygonMesh mesh;
  try
  {
    nis.reconstruct (mesh);
    ADD_FAILURE () << "no error";
  }
  catch (const ReconstructionError &e)
  {
    EXPECT_NE (std::string (e.what ()).find ("2 of 1200 normals are of zero length or not finite"), std::string::npos)
        << e.what ();
  }
}
