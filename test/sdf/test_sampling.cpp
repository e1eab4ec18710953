// The unit-box normalisation and the query sampling.
#include "test_shapes.h"

#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/sdf/sdf_trainer.h>
#include <pcl_neural_sdf/sdf/query_sampling.h>
#include <pcl_neural_sdf/surface/neural_implicit_surface.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <set>

using namespace pcl_neural_sdf;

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
  // The median nearest-neighbour distance from the same search; a duplicated point's 0 is not counted.
  float spacing = -1;
  kthNeighbourDistance (grid, 6, 0, &spacing);
  EXPECT_NEAR (spacing, h, 1e-6);
  PointMatrix doubled (2 * grid.rows (), 3);
  doubled << grid, grid;
  kthNeighbourDistance (doubled, 6, 0, &spacing);
  EXPECT_NEAR (spacing, h, 1e-6);
  kthNeighbourDistance (PointMatrix::Zero (10, 3), 3, 0, &spacing);
  EXPECT_EQ (spacing, 0.f);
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
  SdfOptions o = SdfPresets::get ("funsr");  // the reference's sampling settings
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

TEST (Sampling, BoundaryPointsOfASolidAndOfASurface)
{
  // A solid 16³ lattice cube: the outer layer is boundary, the interior beyond two layers is not.
  PointMatrix cube (16 * 16 * 16, 3);
  int r = 0;
  for (int i = 0; i < 16; ++i)
    for (int j = 0; j < 16; ++j)
      for (int k = 0; k < 16; ++k)
        cube.row (r++) << float (i), float (j), float (k);
  const CloudBoundary cb = boundaryPoints (cube, 50, 1);
  const std::vector<int> &b = cb.index;
  std::set<int> in (b.begin (), b.end ());
  int outer = 0, outer_found = 0, deep = 0, deep_found = 0;
  for (int i = 0; i < cube.rows (); ++i)
  {
    const Eigen::Array3f p = cube.row (i).transpose ().array ();
    const float layer = std::min (p.minCoeff (), 15.f - p.maxCoeff ());  // 0 = on a face
    if (layer == 0)
      ++outer, outer_found += in.count (i);
    if (layer >= 3)
      ++deep, deep_found += in.count (i);
  }
  EXPECT_EQ (outer_found, outer);
  EXPECT_EQ (deep_found, 0) << "of " << deep;
  EXPECT_EQ (b, boundaryPoints (cube, 50, 2).index);  // independent of the thread count
  EXPECT_FLOAT_EQ (cb.spacing, 1.f);
  // Outward: the middle of the face x = 0 points along −x; a corner along the diagonal away from the cube.
  for (std::size_t j = 0; j < b.size (); ++j)
  {
    const Eigen::Vector3f p = cube.row (b[j]).transpose (), d = cb.outward.row (j).transpose ();
    if (p == Eigen::Vector3f (0, 7, 8))
    {
      EXPECT_GT (d.dot (Eigen::Vector3f (-1, 0, 0)), 0.99f);
    }
    if (p == Eigen::Vector3f (15, 15, 15))
    {
      EXPECT_GT (d.dot (Eigen::Vector3f (1, 1, 1).normalized ()), 0.99f);
    }
  }
  // A sphere's surface sampled densely: every point is on the boundary (flat neighbourhoods).
  PointMatrix sphere (2000, 3);
  const PointMatrix raw = test_shapes::randomPoints (2000, 3);
  for (int i = 0; i < 2000; ++i)
    sphere.row (i) = raw.row (i).normalized () * 10.f;
  const CloudBoundary sb = boundaryPoints (sphere, 20, 1);
  EXPECT_EQ (sb.index.size (), 2000u);
  EXPECT_EQ (sb.outward.cwiseAbs ().maxCoeff (), 0.f);  // flat: no side known
  EXPECT_THROW (boundaryPoints (sphere.topRows (10), 20), std::invalid_argument);
}

TEST (Sampling, DownsamplingAboveTheLimit)
{
  SdfOptions o = SdfPresets::get ("funsr");  // farthest-point downsampling
  o.sampling.downsample_limit = 1000;
  o.sampling.fps_sizes = {50, 150};
  const PointMatrix cloud = test_shapes::randomPoints (3000, 5);
  const PointMatrix fps = QuerySampler (o).downsample (cloud, 1);
  EXPECT_EQ (fps.rows (), 200);
  o.sampling.downsample_method = DownsampleMethod::Random;
  EXPECT_EQ (QuerySampler (o).downsample (cloud, 1).rows (), 200);
  o.sampling.downsample_limit = 5000;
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
