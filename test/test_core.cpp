// Normalisation, sampling statistics, the field's gradient, save/load, determinism, topology, error handling.
#include "test_shapes.h"

#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/sdf/neural_sdf_trainer.h>
#include <pcl_neural_sdf/sdf/query_sampling.h>
#include <pcl_neural_sdf/surface/neural_implicit_surface.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <set>

using namespace pcl_neural_sdf;

namespace
{
/** A tiny, fast configuration: enough to exercise every code path, not to be accurate. */
NeuralSdfOptions
tinyOptions ()
{
  NeuralSdfOptions o;
  o.hidden_layers = 2;
  o.hidden_width = 32;
  o.skip_layer = 1;
  o.disc_width = 16;
  o.knn_k = 10;
  o.queries_per_point = 5;
  o.uniform_queries = 500;
  o.inner_lattice = 10;
  o.outer_lattice = 8;
  o.iterations = 20;
  o.warmup_iterations = 5;
  o.batch_size = 256;
  o.resolution = 24;
  o.threads = 1;
  return o;
}

std::string
tempPath (const std::string &name)
{
  return ::testing::TempDir () + "pns_" + std::to_string (::getpid ()) + "_" + name;
}
} // namespace

TEST (Normalisation, RoundTripAndUnitBox)
{
  PointMatrix p = test_shapes::randomPoints (500, 7, -3.f, 11.f);
  p.col (2) *= 0.25f;  // anisotropic: the largest extent sets the scale
  const auto n = UnitBoxNormalisation::fromPoints (p);
  const PointMatrix q = n.toNormalised (p);
  EXPECT_NEAR (q.colwise ().maxCoeff ().maxCoeff (), 0.5f, 1e-5);
  EXPECT_NEAR (q.colwise ().minCoeff ().minCoeff (), -0.5f, 1e-5);
  const Eigen::RowVector3f ext = q.colwise ().maxCoeff () - q.colwise ().minCoeff ();
  EXPECT_NEAR (ext.maxCoeff (), 1.f, 1e-5);
  EXPECT_LT ((n.toInput (q) - p).cwiseAbs ().maxCoeff (), 1e-4f);
  const Eigen::Vector3d c (1, 2, 3);
  EXPECT_LT ((n.pointToInput (n.pointToNormalised (c)) - c).norm (), 1e-12);
}

TEST (Normalisation, RejectsBadClouds)
{
  EXPECT_THROW (UnitBoxNormalisation::fromPoints (PointMatrix (0, 3)), std::invalid_argument);
  PointMatrix p = test_shapes::randomPoints (10, 1);
  p (3, 1) = std::numeric_limits<float>::quiet_NaN ();
  EXPECT_THROW (UnitBoxNormalisation::fromPoints (p), std::invalid_argument);
  PointMatrix same = PointMatrix::Ones (5, 3);
  EXPECT_THROW (UnitBoxNormalisation::fromPoints (same), std::invalid_argument);
}

TEST (Sampling, SigmaIsTheKthNeighbourDistance)
{
  // On a lattice of spacing h the 6 face neighbours are at h, the 12 edge neighbours at h√2.
  PointMatrix grid (0, 3);
  std::vector<Eigen::RowVector3f> pts;
  const float h = 0.1f;
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 7; ++j)
      for (int k = 0; k < 7; ++k)
        pts.emplace_back (i * h, j * h, k * h);
  grid.resize (pts.size (), 3);
  for (std::size_t i = 0; i < pts.size (); ++i)
    grid.row (i) = pts[i];
  const auto centre = 3 * 49 + 3 * 7 + 3;
  EXPECT_NEAR (kthNeighbourDistance (grid, 6)[centre], h, 1e-6);
  EXPECT_NEAR (kthNeighbourDistance (grid, 18)[centre], h * std::sqrt (2.f), 1e-6);
  // Brute force on random points.
  const PointMatrix r = test_shapes::randomPoints (300, 3);
  const Eigen::VectorXf s = kthNeighbourDistance (r, 50);
  for (int i : {0, 17, 299})
  {
    std::vector<float> d;
    for (Eigen::Index j = 0; j < r.rows (); ++j)
      if (j != i)
        d.push_back ((r.row (j) - r.row (i)).norm ());
    std::nth_element (d.begin (), d.begin () + 49, d.end ());
    EXPECT_NEAR (s[i], d[49], 1e-5);
  }
  EXPECT_THROW (kthNeighbourDistance (test_shapes::randomPoints (50, 1), 50), std::invalid_argument);
}

TEST (Sampling, CountsLatticeShareAndTargets)
{
  NeuralSdfOptions o;  // the reference's sampling settings
  const PointMatrix cloud = test_shapes::randomPoints (2000, 11, -0.5f, 0.5f);
  const QuerySamples s = QuerySampler (o).sample (cloud, 42);
  ASSERT_EQ (s.centres.rows (), 2000);
  EXPECT_EQ (s.num_near, 2000u * 20u);
  EXPECT_EQ (s.num_uniform, 30000u);
  ASSERT_EQ (static_cast<std::size_t> (s.queries.rows ()), 40000u + 30000u);
  ASSERT_EQ (s.targets.rows (), s.queries.rows ());
  // Uniform queries are distinct lattice points: 70³ on [-0.5,0.5]³ or 50³ on [-1,1]³.
  std::set<std::tuple<int, int, int>> seen;
  std::size_t inner = 0;
  for (std::size_t i = s.num_near; i < s.num_near + s.num_uniform; ++i)
  {
    const Eigen::RowVector3f q = s.queries.row (i);
    const Eigen::RowVector3f a = (q.array () + 0.5f) * 69.f, b = (q.array () + 1.f) * 24.5f;
    const bool on_inner = (a - a.array ().round ().matrix ()).cwiseAbs ().maxCoeff () < 1e-3f && q.cwiseAbs ().maxCoeff () <= 0.5f;
    const bool on_outer = (b - b.array ().round ().matrix ()).cwiseAbs ().maxCoeff () < 1e-3f;
    EXPECT_TRUE (on_inner || on_outer) << q;
    inner += on_inner && !on_outer;
    seen.emplace (int (std::lround (q.x () * 1e4)), int (std::lround (q.y () * 1e4)), int (std::lround (q.z () * 1e4)));
  }
  EXPECT_EQ (seen.size (), s.num_uniform);
  // The inner lattice holds 343000 of the 468000 lattice points: about 73 % of a uniform draw.
  EXPECT_NEAR (double (inner) / s.num_uniform, 343000.0 / 468000.0, 0.03);
  // Near queries: Gaussian around their centre with σ of that centre: E‖q−c‖²/σ² = 3.
  double acc = 0;
  for (std::size_t i = 0; i < s.num_near; ++i)
  {
    const std::size_t c = i / 20;
    acc += (s.queries.row (i) - s.centres.row (c)).squaredNorm () / double (s.sigma[c] * s.sigma[c]);
  }
  EXPECT_NEAR (acc / s.num_near, 3.0, 0.06);
  // Targets are the exact nearest cloud points (brute force on a subset).
  for (std::size_t i = 0; i < static_cast<std::size_t> (s.queries.rows ()); i += 997)
  {
    Eigen::Index best;
    (cloud.rowwise () - s.queries.row (i)).rowwise ().squaredNorm ().minCoeff (&best);
    EXPECT_NEAR ((s.targets.row (i) - s.queries.row (i)).norm (), (cloud.row (best) - s.queries.row (i)).norm (), 1e-6);
  }
}

TEST (Sampling, DownsamplingAboveTheLimit)
{
  NeuralSdfOptions o;
  o.downsample_limit = 1000;
  o.fps_sizes = {50, 150};
  const PointMatrix cloud = test_shapes::randomPoints (3000, 5);
  const PointMatrix fps = QuerySampler (o).downsample (cloud, 1);
  EXPECT_EQ (fps.rows (), 200);
  o.downsample_method = DownsampleMethod::Random;
  EXPECT_EQ (QuerySampler (o).downsample (cloud, 1).rows (), 200);
  o.downsample_limit = 5000;
  EXPECT_EQ (QuerySampler (o).downsample (cloud, 1).rows (), 3000);
  // Farthest-point samples spread out: their closest pair is farther apart than a random subset's.
  auto closestPair = [] (const PointMatrix &m) {
    float best = 1e9f;
    for (Eigen::Index i = 0; i < m.rows (); ++i)
      for (Eigen::Index j = i + 1; j < m.rows (); ++j)
        best = std::min (best, (m.row (i) - m.row (j)).norm ());
    return best;
  };
  const auto idx = farthestPointSampling (cloud, 100, 3);
  PointMatrix f (100, 3), r (100, 3);
  for (int i = 0; i < 100; ++i)
  {
    f.row (i) = cloud.row (idx[i]);
    r.row (i) = cloud.row (i);
  }
  EXPECT_GT (closestPair (f), 3 * closestPair (r));
  EXPECT_EQ (std::set<int> (idx.begin (), idx.end ()).size (), 100u);
  // Independent of the thread count.
  EXPECT_EQ (farthestPointSampling (cloud, 100, 3, 1), farthestPointSampling (cloud, 100, 3, 2));
}

TEST (Field, GradientMatchesFiniteDifferences)
{
  NeuralSdfOptions o = tinyOptions ();
  o.hidden_layers = 3;
  o.skip_layer = 2;
  o.iterations = 30;
  const PointMatrix cloud = test_shapes::randomPoints (400, 9, 10.f, 30.f);  // input frame, scale 20
  const NeuralSdfField f = NeuralSdfTrainer (o).train (cloud);
  const PointMatrix x = test_shapes::randomPoints (50, 4, 12.f, 28.f);
  Eigen::VectorXf s;
  PointMatrix g;
  f.evaluateWithGradient (x, s, g);
  EXPECT_LT ((s - f.evaluate (x)).cwiseAbs ().maxCoeff (), 1e-5f);
  const float eps = 1e-2f;  // input units; the field varies on the scale of the box (20)
  for (int a = 0; a < 3; ++a)
  {
    PointMatrix xp = x, xm = x;
    xp.col (a).array () += eps;
    xm.col (a).array () -= eps;
    const Eigen::VectorXf fd = (f.evaluate (xp) - f.evaluate (xm)) / (2 * eps);
    // ReLU networks are piecewise linear: a kink between x±eps can spoil a few of the 50 points.
    int agree = 0;
    for (Eigen::Index i = 0; i < x.rows (); ++i)
      agree += std::fabs (fd[i] - g (i, a)) < 2e-3f + 1e-2f * std::fabs (g (i, a));
    EXPECT_GE (agree, 47) << "axis " << a;
  }
}

TEST (Field, SaveLoadRoundTripAndCorruptFiles)
{
  const PointMatrix cloud = test_shapes::randomPoints (300, 2, -5.f, 5.f);
  const NeuralSdfField f = NeuralSdfTrainer (tinyOptions ()).train (cloud);
  const std::string path = tempPath ("field.nsdf");
  f.save (path);
  const NeuralSdfField g = NeuralSdfField::load (path);
  const PointMatrix x = test_shapes::randomPoints (100, 3, -6.f, 6.f);
  EXPECT_LT ((f.evaluate (x) - g.evaluate (x)).cwiseAbs ().maxCoeff (), 1e-6f);
  EXPECT_EQ (f.architecture (), g.architecture ());
  EXPECT_NEAR (g.normalisation ().scale, f.normalisation ().scale, 1e-12);
  EXPECT_LT ((g.normalisation ().box_max - f.normalisation ().box_max).norm (), 1e-12);
  // Truncated file: a clear error naming the file.
  {
    std::ifstream in (path, std::ios::binary);
    std::string all ((std::istreambuf_iterator<char> (in)), std::istreambuf_iterator<char> ());
    std::ofstream out (path + ".cut", std::ios::binary);
    out.write (all.data (), all.size () / 2);
  }
  try
  {
    NeuralSdfField::load (path + ".cut");
    FAIL () << "a truncated field loaded";
  }
  catch (const std::runtime_error &e)
  {
    EXPECT_NE (std::string (e.what ()).find (path + ".cut"), std::string::npos) << e.what ();
  }
  EXPECT_THROW (NeuralSdfField::load (path + ".missing"), std::runtime_error);
  EXPECT_THROW (NeuralSdfField::load (path, "cuda:7"), std::runtime_error);  // no such device here
  std::remove (path.c_str ());
  std::remove ((path + ".cut").c_str ());
}

TEST (Reconstruction, SameSeedSameMeshOtherSeedOtherMesh)
{
  auto cloud = test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (3, 4, 5));
  auto run = [&] (std::uint64_t seed) {
    pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
    NeuralSdfOptions o = tinyOptions ();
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
  NeuralSdfOptions o = tinyOptions ();
  o.iterations = 1000;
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
  // sgemm_ can bind to ATLAS, 3x slower (SPEC §4). The library must not load them (calibration is a separate
  // library for this reason), and scripts/install_deps.sh points libblas.so.3 at OpenBLAS.
  auto cloud = test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (0, 0, 0));
  NeuralSdfOptions o = tinyOptions ();
  o.iterations = 2;
  NeuralSdfTrainer (o).train (test_shapes::toMatrix (*cloud));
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
  NeuralSdfOptions o = tinyOptions ();
  o.iterations = 400;
  o.warmup_iterations = 10;
  o.plateau_window = 20;
  o.plateau_tolerance = 10.0;
  NeuralSdfTrainer trainer (o);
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

  o.plateau_window = 0;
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
    few->push_back (pcl::PointXYZ (i, i * i, 1));
  expectError (few, "knn_k");
  nis.setDevice ("tpu");
  expectError (test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (0, 0, 0)), "unknown device");
}

// ---- topology of simple meshes ----------------------------------------------------------------------------

namespace
{
pcl::PolygonMesh
makeMesh (const std::vector<Eigen::Vector3f> &v, const std::vector<std::array<int, 3>> &f)
{
  pcl::PointCloud<pcl::PointXYZ> c;
  for (const auto &p : v)
    c.push_back (pcl::PointXYZ (p.x (), p.y (), p.z ()));
  pcl::PolygonMesh m;
  pcl::toPCLPointCloud2 (c, m.cloud);
  for (const auto &t : f)
  {
    pcl::Vertices tri;
    tri.vertices = {t[0], t[1], t[2]};
    m.polygons.push_back (tri);
  }
  return m;
}

pcl::PolygonMesh
tetrahedron (const Eigen::Vector3f &o)
{
  return makeMesh ({o, o + Eigen::Vector3f (1, 0, 0), o + Eigen::Vector3f (0, 1, 0), o + Eigen::Vector3f (0, 0, 1)},
                   {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}});
}
} // namespace

TEST (Topology, TetrahedronAndTwoComponents)
{
  const auto t = computeMeshTopology (tetrahedron (Eigen::Vector3f::Zero ()));
  EXPECT_EQ (t.vertices, 4u);
  EXPECT_EQ (t.edges, 6u);
  EXPECT_EQ (t.euler_characteristic, 2);
  EXPECT_EQ (t.genus, 0);
  EXPECT_TRUE (t.watertight);
  EXPECT_TRUE (t.consistently_oriented);
  EXPECT_NEAR (t.volume, 1.0 / 6.0, 1e-9);
  // Two disjoint tetrahedra.
  auto a = tetrahedron (Eigen::Vector3f::Zero ());
  pcl::PointCloud<pcl::PointXYZ> va, vb;
  pcl::fromPCLPointCloud2 (a.cloud, va);
  auto b = tetrahedron (Eigen::Vector3f (5, 0, 0));
  pcl::fromPCLPointCloud2 (b.cloud, vb);
  va += vb;
  pcl::toPCLPointCloud2 (va, a.cloud);
  for (auto p : b.polygons)
  {
    for (auto &i : p.vertices)
      i += 4;
    a.polygons.push_back (p);
  }
  const auto t2 = computeMeshTopology (a);
  EXPECT_EQ (t2.components, 2u);
  EXPECT_EQ (t2.euler_characteristic, 4);
  // An open surface: drop one face → one boundary loop, χ = 1, genus 0, not watertight.
  auto open = tetrahedron (Eigen::Vector3f::Zero ());
  open.polygons.pop_back ();
  const auto t3 = computeMeshTopology (open);
  EXPECT_EQ (t3.boundary_loops, 1u);
  EXPECT_EQ (t3.genus, 0);
  EXPECT_FALSE (t3.watertight);
  // Non-triangle faces are an error.
  auto quad = tetrahedron (Eigen::Vector3f::Zero ());
  quad.polygons[0].vertices.push_back (3);
  EXPECT_THROW (computeMeshTopology (quad), std::invalid_argument);
}

TEST (Topology, MeshedSphereIsWatertightGenusZeroOutward)
{
  SdfMesher mesher;
  mesher.setResolution (40);
  pcl::PolygonMesh mesh;
  SdfMesher::Report rep;
  mesher.setOutputTransform (2.0, Eigen::Vector3d (10, 0, 0));
  mesher.extract (
      [] (const float *x, std::size_t n, float *out) {
        for (std::size_t i = 0; i < n; ++i)
          out[i] = std::sqrt (x[3 * i] * x[3 * i] + x[3 * i + 1] * x[3 * i + 1] + x[3 * i + 2] * x[3 * i + 2]) - 0.4f;
      },
      Eigen::Vector3d::Constant (-0.5), Eigen::Vector3d::Constant (0.5), mesh, &rep);
  const auto t = computeMeshTopology (mesh);
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (t.genus, 0);
  EXPECT_TRUE (t.watertight);
  EXPECT_TRUE (t.consistently_oriented);
  EXPECT_EQ (t.non_manifold_vertices, 0u);
  // Outward: positive volume ≈ 4/3 π (0.8)³ after the ×2 output scale.
  EXPECT_NEAR (t.volume, 4.0 / 3.0 * M_PI * 0.512, 0.03);
  for (const auto &p : test_shapes::meshVertices (mesh))
    EXPECT_NEAR ((Eigen::Vector3f (p.x, p.y, p.z) - Eigen::Vector3f (10, 0, 0)).norm (), 0.8f, 0.01f);
  // Coarse-to-fine evaluated far fewer nodes than the dense grid, and gives the same surface.
  SdfMesher dense = mesher;
  dense.setDense (true);
  pcl::PolygonMesh mesh_dense;
  SdfMesher::Report rep_dense;
  dense.extract (
      [] (const float *x, std::size_t n, float *out) {
        for (std::size_t i = 0; i < n; ++i)
          out[i] = std::sqrt (x[3 * i] * x[3 * i] + x[3 * i + 1] * x[3 * i + 1] + x[3 * i + 2] * x[3 * i + 2]) - 0.4f;
      },
      Eigen::Vector3d::Constant (-0.5), Eigen::Vector3d::Constant (0.5), mesh_dense, &rep_dense);
  EXPECT_LT (rep.evaluations, rep_dense.evaluations);
  EXPECT_EQ (mesh.polygons.size (), mesh_dense.polygons.size ());
  EXPECT_EQ (mesh.cloud.data, mesh_dense.cloud.data);
}

// ---- surface distances ----------------------------------------------------------------------------------------

#include <pcl_neural_sdf/evaluation/surface_distance.h>

namespace
{
pcl::PolygonMesh
sphereMesh (double r, const Eigen::Vector3d &c, int resolution = 64)
{
  SdfMesher m;
  m.setResolution (resolution);
  pcl::PolygonMesh mesh;
  m.extract (
      [&] (const float *x, std::size_t n, float *out) {
        for (std::size_t i = 0; i < n; ++i)
          out[i] = float ((Eigen::Vector3d (x[3 * i], x[3 * i + 1], x[3 * i + 2]) - c).norm () - r);
      },
      c - Eigen::Vector3d::Constant (r + 2), c + Eigen::Vector3d::Constant (r + 2), mesh);
  return mesh;
}
} // namespace

TEST (SurfaceDistance, ConcentricSpheresGiveTheirGap)
{
  const Eigen::Vector3d c (5, -3, 2);
  const auto a = sphereMesh (10.0, c), b = sphereMesh (12.0, c);
  SurfaceDistanceOptions o;
  o.samples = 20000;
  o.repeats = 3;
  const auto r = compareSurfaces (a, b, o);
  // The gap δ = 2 mm. Sample spacing g ≈ 0.25 mm adds in quadrature (√(δ² + g²) ≈ 2.02 at worst); marching cubes at
  // ~0.4 mm cells is within ~0.01 mm of the spheres.
  EXPECT_NEAR (r.mean.cd_l1, 2.0, 0.03);
  EXPECT_NEAR (r.mean.hausdorff, 2.0, 0.08);
  EXPECT_NEAR (r.mean.aad, 2.0, 0.02);
  EXPECT_NEAR (r.mean.cd_l2_root, 2.0, 0.03);
  EXPECT_NEAR (r.mean.accuracy, 2.0, 0.03);
  EXPECT_NEAR (r.mean.completeness, 2.0, 0.03);
  EXPECT_LE (r.mean.hd95, r.mean.hausdorff + 1e-9);
  EXPECT_LT (r.stddev.cd_l1, 0.01);
  // Per-vertex distances of `a` to `b`'s surface are the gap.
  EXPECT_NEAR (r.pred_vertex_distance.mean (), 2.0, 0.02);
  // Identical meshes: zero point-to-surface distance; the sampled Chamfer is the sampling's own spacing
  // (about half the 0.25 mm mean spacing), not zero.
  const auto same = compareSurfaces (a, a, o);
  EXPECT_LT (same.mean.aad, 1e-6);
  EXPECT_LT (same.mean.cd_l1, 0.2);
}

TEST (SurfaceDistance, MetricDefinitionsOnHandValues)
{
  Eigen::VectorXd p2g (4), g2p (2);
  p2g << 1, 2, 3, 4;
  g2p << 0, 2;
  const auto m = metricsFromDistances (p2g, g2p, p2g, g2p);
  EXPECT_DOUBLE_EQ (m.accuracy, 2.5);
  EXPECT_DOUBLE_EQ (m.completeness, 1.0);
  EXPECT_DOUBLE_EQ (m.cd_l1, 1.75);
  EXPECT_DOUBLE_EQ (m.cd_l2, 0.5 * (30.0 / 4 + 4.0 / 2));
  EXPECT_DOUBLE_EQ (m.hausdorff, 4.0);
  EXPECT_DOUBLE_EQ (m.hd95, 4.0);
  EXPECT_DOUBLE_EQ (m.aad, 1.75);
}

TEST (SurfaceDistance, SamplingIsUniformByAreaAndBadMeshesAreErrors)
{
  // Two triangles, one with 3× the area of the other: about 3× the samples.
  pcl::PointCloud<pcl::PointXYZ> v;
  v.push_back (pcl::PointXYZ (0, 0, 0));
  v.push_back (pcl::PointXYZ (1, 0, 0));
  v.push_back (pcl::PointXYZ (0, 1, 0));
  v.push_back (pcl::PointXYZ (10, 0, 0));
  v.push_back (pcl::PointXYZ (13, 0, 0));
  v.push_back (pcl::PointXYZ (10, 1, 0));
  pcl::PolygonMesh m;
  pcl::toPCLPointCloud2 (v, m.cloud);
  pcl::Vertices t1, t2;
  t1.vertices = {0, 1, 2};
  t2.vertices = {3, 4, 5};
  m.polygons = {t1, t2};
  const PointMatrix s = sampleSurface (m, 40000, 3);
  const double big = (s.col (0).array () > 5).cast<double> ().sum ();
  EXPECT_NEAR (big / (40000 - big), 3.0, 0.1);
  EXPECT_TRUE ((sampleSurface (m, 100, 3) - sampleSurface (m, 100, 3)).isZero ());
  pcl::PolygonMesh empty;
  pcl::toPCLPointCloud2 (pcl::PointCloud<pcl::PointXYZ> (), empty.cloud);
  EXPECT_THROW (compareSurfaces (empty, m), std::invalid_argument);
  auto quad = m;
  quad.polygons[0].vertices.push_back (3);
  EXPECT_THROW (compareSurfaces (quad, m), std::invalid_argument);
  auto nan = m;
  v[1].x = std::numeric_limits<float>::quiet_NaN ();
  pcl::toPCLPointCloud2 (v, nan.cloud);
  pcl::PolygonMesh no_faces;
  pcl::toPCLPointCloud2 (v, no_faces.cloud);
  EXPECT_THROW (compareSurfaces (no_faces, m), std::invalid_argument);
  EXPECT_THROW (compareSurfaces (nan, m), std::invalid_argument);
}

TEST (SurfaceDistance, BoundedSearchIsExact)
{
  // The bounded search (used with the nearest-sample distance) must agree with the unbounded one.
  const auto mesh = sphereMesh (10.0, Eigen::Vector3d::Zero (), 40);
  const PointToSurfaceDistance d (mesh);
  const PointMatrix q = test_shapes::randomPoints (2000, 17, -14.f, 14.f);
  const Eigen::VectorXd exact = d.distances (q);
  // Any point of the surface gives a valid bound: the nearest mesh vertex.
  pcl::PointCloud<pcl::PointXYZ> verts;
  pcl::fromPCLPointCloud2 (mesh.cloud, verts);
  Eigen::VectorXd bound (q.rows ());
  for (Eigen::Index i = 0; i < q.rows (); ++i)
  {
    double best = 1e9;
    for (const auto &p : verts)
      best = std::min (best, double ((p.getVector3fMap () - q.row (i).transpose ()).norm ()));
    bound[i] = best;
  }
  const Eigen::VectorXd bounded = d.distances (q, &bound);
  EXPECT_LT ((bounded - exact).cwiseAbs ().maxCoeff (), 1e-5);
  // And against the analytic sphere (marching cubes at 0.35 mm cells: within 0.01 mm).
  for (Eigen::Index i = 0; i < q.rows (); i += 50)
    EXPECT_NEAR (exact[i], std::fabs (q.row (i).norm () - 10.0), 0.02);
}
