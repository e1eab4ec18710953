// The grid field (FieldType::Grid): its hand-written loss derivatives, the distance transform of its warm start, and
// its LibTorch module against the plain C++ interpolation. Internal headers, like test_losses.
#include "mesh/distance_transform.h"
#include "mesh/grid_flood.h"
#include "mesh/marching_cubes.h"
#include "mesh/point_bins.h"
#include "mesh/point_index.h"
#include "sdf/grid_pull.h"
#include "sdf/grid_sdf.h"
#include "sdf/grid_warm_start.h"

#include <pcl_neural_sdf/mesh/components.h>
#include <pcl_neural_sdf/mesh/triangle_mesh.h>
#include <pcl_neural_sdf/mesh/weld.h>
#include <pcl_neural_sdf/sdf/sdf_presets.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::detail;

namespace
{
double
lossAt (const float c[8], const float u[3], float h, const float q[3], const float t[3], bool squared, double lambda)
{
  float dc[8] = {0};
  double pull = 0, scc = 0;
  EXPECT_TRUE (queryLossGradient (c, u, h, q, t, squared, lambda, 1.f, dc, pull, scc));
  return pull + lambda * scc;
}
} // namespace

TEST (GridField, QueryLossGradientMatchesFiniteDifferences)
{
  std::mt19937 rng (7);
  std::uniform_real_distribution<float> uni (0.f, 1.f), val (-0.05f, 0.05f);
  const float h = 0.02f;
  int checked = 0;
  for (int trial = 0; trial < 40; ++trial)
  {
    float c[8], u[3], q[3], t[3];
    // A roughly planar field (gradient ~ x) plus noise, so ∇s is well away from 0.
    for (int k = 0; k < 8; ++k)
      c[k] = 0.01f + h * ((k & 1) ? 1.f : 0.f) + 0.3f * h * val (rng) / 0.05f;
    for (int a = 0; a < 3; ++a)
    {
      u[a] = uni (rng);
      q[a] = h * u[a];
      t[a] = q[a] + 0.02f * (uni (rng) - 0.5f);
    }
    for (bool squared : {false, true})
      for (double lambda : {0.0, 0.005, 0.5})
      {
        float dc[8] = {0};
        double pull, scc;
        ASSERT_TRUE (queryLossGradient (c, u, h, q, t, squared, lambda, 1.f, dc, pull, scc));
        for (int k = 0; k < 8; ++k)
        {
          const float eps = 1e-4f;
          float cp[8], cm[8];
          std::copy (c, c + 8, cp);
          std::copy (c, c + 8, cm);
          cp[k] += eps;
          cm[k] -= eps;
          const double fd = (lossAt (cp, u, h, q, t, squared, lambda) - lossAt (cm, u, h, q, t, squared, lambda)) / (2 * eps);
          EXPECT_NEAR (dc[k], fd, 2e-2 * std::max (1.0, std::fabs (fd))) << "trial " << trial << " corner " << k;
          ++checked;
        }
      }
  }
  EXPECT_EQ (checked, 40 * 6 * 8);
}

TEST (GridField, QueryLossIsZeroOnTheSurfaceOfAPlane)
{
  // s = x − 0.5h (a plane through the cell's middle): a query at distance d from it pulls exactly onto its target.
  const float h = 1.f;
  float c[8];
  for (int k = 0; k < 8; ++k)
    c[k] = ((k & 1) ? 1.f : 0.f) - 0.5f;
  const float u[3] = {0.8f, 0.3f, 0.6f}, q[3] = {0.8f, 0.3f, 0.6f}, t[3] = {0.5f, 0.3f, 0.6f};
  float dc[8] = {0};
  double pull, scc;
  ASSERT_TRUE (queryLossGradient (c, u, h, q, t, false, 0.0, 1.f, dc, pull, scc));
  EXPECT_NEAR (pull, 0.0, 1e-6);
  // A flat field has no direction: nothing to learn from it.
  const float flat[8] = {0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f};
  EXPECT_FALSE (queryLossGradient (flat, u, h, q, t, false, 0.0, 1.f, dc, pull, scc));
}

TEST (GridField, DistanceTransformMatchesBruteForce)
{
  const std::array<int, 3> dims{{7, 5, 6}};
  const std::size_t n = 7 * 5 * 6;
  std::mt19937 rng (3);
  std::vector<unsigned char> feature (n, 0);
  for (auto &f : feature)
    f = rng () % 9 == 0;
  const std::vector<float> d2 = squaredDistanceTransform (feature, dims);
  for (int k = 0; k < 6; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 7; ++i)
      {
        double best = 1e30;
        for (int z = 0; z < 6; ++z)
          for (int y = 0; y < 5; ++y)
            for (int x = 0; x < 7; ++x)
              if (feature[(std::size_t (z) * 5 + y) * 7 + x])
                best = std::min (best, double ((x - i) * (x - i) + (y - j) * (y - j) + (z - k) * (z - k)));
        EXPECT_FLOAT_EQ (d2[(std::size_t (k) * 5 + j) * 7 + i], float (best)) << i << " " << j << " " << k;
      }
}

TEST (GridField, TheComplementTransformIsTheTransformOfTheInvertedMaskOnAnyThreadCount)
{
  // Lines taken in another order, one thread or two: the same distances; with `complement` the distances to the
  // nodes where the mask is not set.
  const std::array<int, 3> dims{{13, 9, 11}};
  const std::size_t n = 13 * 9 * 11;
  std::mt19937 rng (5);
  std::vector<unsigned char> mask (n), inverted (n);
  for (std::size_t i = 0; i < n; ++i)
    inverted[i] = !(mask[i] = rng () % 4 == 0);
  const std::vector<float> direct = squaredDistanceTransform (inverted, dims, 1);
  EXPECT_EQ (squaredDistanceTransform (mask, dims, 1, true), direct);
  EXPECT_EQ (squaredDistanceTransform (mask, dims, 2, true), direct);
  EXPECT_EQ (squaredDistanceTransform (inverted, dims, 2), direct);
  EXPECT_GT (*std::max_element (direct.begin (), direct.end ()), 0.f);
}

TEST (GridField, BinnedSecondNearestDistancesAreTheKdTreesFloats)
{
  // A lattice with duplicated points, a noisy surface with a far outlier, a random solid: for queries among the
  // points, off them and outside the box, the kd-tree's second distance bit for bit (the outlier and the query
  // outside the box answered by the tree).
  std::mt19937 rng (17);
  std::normal_distribution<float> noise (0.f, 0.01f);
  std::uniform_real_distribution<float> unit (-1.f, 1.f);
  std::vector<PointMatrix> clouds;
  {
    PointMatrix lattice (40 * 30 * 20 + 500, 3);
    Eigen::Index r = 0;
    for (int k = 0; k < 20; ++k)
      for (int j = 0; j < 30; ++j)
        for (int i = 0; i < 40; ++i)
          lattice.row (r++) = Eigen::RowVector3f (0.013f * float (i) - 0.2f, 0.013f * float (j) + 0.1f, 0.013f * float (k));
    for (int d = 0; d < 500; ++d)
      lattice.row (r++) = lattice.row (Eigen::Index (rng () % 24000));
    clouds.push_back (lattice);
  }
  {
    PointMatrix sphere (30001, 3);
    for (Eigen::Index i = 0; i < 30000; ++i)
    {
      Eigen::Vector3f d (unit (rng), unit (rng), unit (rng));
      d = d.normalized () * 0.5f + Eigen::Vector3f (noise (rng), noise (rng), noise (rng));
      sphere.row (i) = d.transpose ();
    }
    sphere.row (30000) = Eigen::RowVector3f (40.f, -3.f, 7.f);
    clouds.push_back (sphere);
  }
  {
    PointMatrix solid (50000, 3);
    for (Eigen::Index i = 0; i < solid.rows (); ++i)
      solid.row (i) = Eigen::RowVector3f (unit (rng), 0.3f * unit (rng), 0.6f * unit (rng));
    clouds.push_back (solid);
  }
  for (std::size_t c = 0; c < clouds.size (); ++c)
  {
    const PointMatrix &cloud = clouds[c];
    PointMatrix queries (2003, 3);
    for (Eigen::Index i = 0; i < 2000; ++i)
      queries.row (i) = cloud.row ((i * 7919) % cloud.rows ());
    queries.row (2000) = cloud.row (cloud.rows () - 1);
    queries.row (2001) = 0.5f * (cloud.row (3) + cloud.row (cloud.rows () / 2));
    queries.row (2002) = Eigen::RowVector3f (-60.f, 2.f, 2.f);
    std::vector<int> idx;
    std::vector<float> dist;
    PointIndex (cloud).knn (queries, 2, idx, dist, 1);
    for (const int threads : {1, 2})
    {
      const Eigen::VectorXf binned = secondNearestDistances (cloud, queries, threads);
      ASSERT_EQ (binned.size (), queries.rows ());
      for (Eigen::Index i = 0; i < queries.rows (); ++i)
        ASSERT_EQ (binned[i], dist[std::size_t (2 * i + 1)]) << "cloud " << c << ", query " << i << ", " << threads << " thread(s)";
    }
  }
}

TEST (GridField, TheScanlineFloodFromTheBorderReachesWhatANodeByNodeFloodReaches)
{
  // Random walls (40 % of the nodes, and slabs that cut off pockets): the scanline fill's set is the 6-connected
  // node-by-node flood's, from every passable border node.
  std::mt19937 rng (11);
  for (int trial = 0; trial < 20; ++trial)
  {
    const std::array<std::int64_t, 3> dims{{7 + trial % 13, 5 + trial % 7, 3 + trial % 5}};
    const std::size_t n = std::size_t (dims[0] * dims[1] * dims[2]);
    std::vector<unsigned char> wall (n);
    std::bernoulli_distribution blocked (trial < 10 ? 0.4 : 0.25);
    for (auto &w : wall)
      w = blocked (rng);
    const auto passable = [&] (std::int64_t node) { return wall[std::size_t (node)] == 0; };
    std::vector<unsigned char> expected (n, 0);
    std::vector<std::int64_t> stack;
    for (std::int64_t k = 0; k < dims[2]; ++k)
      for (std::int64_t j = 0; j < dims[1]; ++j)
        for (std::int64_t i = 0; i < dims[0]; ++i)
        {
          const std::int64_t node = i + dims[0] * (j + dims[1] * k);
          const bool border = i == 0 || j == 0 || k == 0 || i == dims[0] - 1 || j == dims[1] - 1 || k == dims[2] - 1;
          if (border && passable (node) && !expected[std::size_t (node)])
          {
            expected[std::size_t (node)] = 1;
            stack.push_back (node);
            pcl_neural_sdf::detail::floodFill (dims, stack, expected, passable);
          }
        }
    const std::vector<unsigned char> got = pcl_neural_sdf::detail::floodFromBorder (dims, passable);
    ASSERT_EQ (got, expected) << "trial " << trial;
    ASSERT_GT (std::count (got.begin (), got.end (), 1), 0);
  }
}

TEST (GridField, TorchModuleMatchesInterpolationInsideAndOutside)
{
  SdfGrid g;
  g.dims = {{4, 5, 3}};
  g.origin = Eigen::Vector3d (-0.2, -0.3, -0.1);
  g.cell = 0.1;
  std::mt19937 rng (5);
  std::uniform_real_distribution<float> v (-0.2f, 0.2f), p (-0.5f, 0.5f);
  g.values.resize (g.nodes ());
  for (auto &x : g.values)
    x = v (rng);
  GridSdf model (g.dims, g.origin, g.cell);
  model.setValues (g.values);
  const int m = 200;
  torch::Tensor x = torch::empty ({m, 3});
  for (int i = 0; i < m; ++i)
    for (int a = 0; a < 3; ++a)
      x[i][a] = p (rng);
  x.requires_grad_ (true);
  const torch::Tensor s = model.forward (x);
  const torch::Tensor grad = torch::autograd::grad ({s}, {x}, {torch::ones_like (s)})[0];
  int outside = 0;
  for (int i = 0; i < m; ++i)
  {
    const float pt[3] = {x[i][0].item<float> (), x[i][1].item<float> (), x[i][2].item<float> ()};
    float gr[3];
    const float expected = g.sample (pt, gr);
    EXPECT_NEAR (s[i][0].item<float> (), expected, 1e-5);
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR (grad[i][a].item<float> (), gr[a], 1e-3) << "point " << i << " axis " << a;
    bool in = true;
    for (int a = 0; a < 3; ++a)
      in = in && pt[a] >= g.origin[a] && pt[a] <= g.origin[a] + g.cell * (g.dims[a] - 1);
    outside += !in;
  }
  EXPECT_GT (outside, 50);  // the clamped extension was exercised
  // Saved architecture rebuilds the same model shape.
  const auto rebuilt = makeGridSdf (model.architecture ());
  EXPECT_EQ (rebuilt->architecture (), model.architecture ());
  auto bad = model.architecture ();
  bad["grid_nx"] = "1";
  EXPECT_THROW (makeGridSdf (bad), std::runtime_error);
}

namespace
{
/** The centres of an n[0] × n[1] × n[2] box of voxels of size s, the first at lo. */
PointMatrix
voxelBox (const int n[3], float s, const Eigen::Vector3f &lo)
{
  PointMatrix pts (n[0] * n[1] * n[2], 3);
  Eigen::Index row = 0;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i)
        pts.row (row++) = lo + s * Eigen::Vector3f (float (i), float (j), float (k));
  return pts;
}
} // namespace

TEST (GridField, WarmStartOfAVoxelisedBoxLiesOnTheVoxelFaces)
{
  // The voxel centres of a 12 × 10 × 8 box (spacing 0.02, corner at an arbitrary offset): unblurred and unclosed, the
  // start's zero level is the voxels' faces, whatever padding puts the box against the grid. When the grid's nodes
  // fell between the centres (a margin of a fractional number of cells), the faces moved outward by up to 0.7 spacing.
  const float s = 0.02f;
  const Eigen::Vector3f lo (0.0137f, -0.2104f, 0.0511f);
  const int n[3] = {12, 10, 8};
  const PointMatrix pts = voxelBox (n, s, lo);
  for (const double padding : {0.1, 0.117, 0.135, 0.152})
  {
    SdfOptions o = SdfPresets::get ("grid");
    o.meshing.padding = padding;
    o.grid.init_blur = 0;
    o.grid.close = 0;
    o.threads = 1;
    const SdfGrid g = GridPull (o).initialGrid (pts);
    // Along each axis through the box's middle: the zero crossing at the first and last centre ∓ half a spacing.
    for (int a = 0; a < 3; ++a)
    {
      Eigen::Vector3f mid = lo + 0.5f * s * Eigen::Vector3f (float (n[0] - 1), float (n[1] - 1), float (n[2] - 1));
      mid[a] = lo[a];
      for (const float face : {lo[a] - 0.5f * s, lo[a] + s * float (n[a] - 1) + 0.5f * s})
      {
        Eigen::Vector3f p = mid;
        p[a] = face;
        EXPECT_NEAR (g.sample (p.data ()), 0.f, 0.02f * s) << "padding " << padding << " axis " << a << " face " << face;
        p[a] = face + (face < lo[a] ? 0.25f : -0.25f) * s;  // a quarter spacing inside
        EXPECT_LT (g.sample (p.data ()), 0.f) << "padding " << padding << " axis " << a;
      }
    }
  }
}

namespace
{
/** The grid preset's warm start of a plate 4 voxels thick (30 × 30 × 4 centres, spacing s, corner lo). */
SdfGrid
plateWarmStart (bool blur_occupancy, float s, const Eigen::Vector3f &lo, double sweep_blur = 1,
                const Eigen::Vector3d &sweep = Eigen::Vector3d::Zero ())
{
  const int n[3] = {30, 30, 4};
  const PointMatrix pts = voxelBox (n, s, lo);
  SdfOptions o = SdfPresets::get ("grid");
  o.threads = 1;
  o.grid.blur_occupancy = blur_occupancy;
  o.grid.sweep_blur = sweep_blur;
  for (int a = 0; a < 3; ++a)
    o.grid.sweep_direction[a] = sweep[a];
  return GridPull (o).initialGrid (pts);
}
} // namespace

TEST (GridField, BlurredOccupancyThinsAThinPlateLess)
{
  // A plate 4 voxels (2σ) thick under the grid preset's blur of σ = 2 cells: blurring the signed distance lifts the
  // mid-plane (the two faces' distances overlap) and moves each face about 0.36 voxel inward; blurring the occupancy
  // moves it about 0.14 (a slab's blurred indicator is ½ at its faces only when it is much thicker than σ). Far from
  // the plate both are the unblurred distance.
  const float s = 0.02f;
  const Eigen::Vector3f lo (-0.3013f, -0.2871f, 0.0207f);
  ASSERT_GT (SdfPresets::get ("grid").grid.init_blur, 0);
  const SdfGrid occupancy = plateWarmStart (true, s, lo), distance = plateWarmStart (false, s, lo);
  Eigen::Vector3f p = lo + 0.5f * s * Eigen::Vector3f (29.f, 29.f, 0.f);
  const float bottom = lo.z () - 0.5f * s, top = lo.z () + 3.5f * s;
  for (const float face : {bottom, top})
  {
    p.z () = face;  // the voxels' face: the start's value there is how far inside the start's surface lies
    EXPECT_GT (occupancy.sample (p.data ()), 0.f) << "face at z = " << face;
    EXPECT_LT (occupancy.sample (p.data ()), 0.18f * s) << "face at z = " << face;
    EXPECT_GT (distance.sample (p.data ()), 0.3f * s) << "face at z = " << face;
    p.z () = face + (face == bottom ? 0.5f : -0.5f) * s;
    EXPECT_LT (occupancy.sample (p.data ()), 0.f) << "half a spacing inside the face at z = " << face;
  }
  p.z () = top + 8 * s;
  EXPECT_NEAR (occupancy.sample (p.data ()), distance.sample (p.data ()), 0.1f * s) << "8 spacings above the plate";
}

namespace
{
/** The grid preset's warm start of a voxelised cylinder along x (radius 6 voxels, 40 long, spacing s, axis through
  * c), with its blur along `direction` 1.5 times that across (zero: none). */
SdfGrid
cylinderWarmStart (const Eigen::Vector3d &direction, float s, const Eigen::Vector3f &c)
{
  std::vector<Eigen::Vector3f> centres;
  for (int i = -20; i < 20; ++i)
    for (int j = -6; j <= 6; ++j)
      for (int k = -6; k <= 6; ++k)
        if (j * j + k * k <= 36)
          centres.push_back (c + s * Eigen::Vector3f (float (i), float (j), float (k)));
  PointMatrix pts (Eigen::Index (centres.size ()), 3);
  for (std::size_t r = 0; r < centres.size (); ++r)
    pts.row (Eigen::Index (r)) = centres[r];
  SdfOptions o = SdfPresets::get ("grid");
  o.threads = 2;
  o.meshing.padding = 0.5;  // room for nodes beyond the line blur's reach
  o.grid.sweep_blur = 1.5;
  for (int a = 0; a < 3; ++a)
    o.grid.sweep_direction[a] = direction[a];
  return GridPull (o).initialGrid (pts);
}
} // namespace

TEST (GridField, BlurAlongTheSweepSmoothsAlongItOnly)
{
  // The extra blur along the sweep (σ 2 → 3 cells along it, tangent to the surface) on a cylinder: along its axis (x)
  // the surface has no curvature, so its middle stays where the isotropic blur put it; across it (y) the blur shrinks
  // it where y is tangent to the surface (at +z: by ≈ σ_extra²/2R, 0.3 … 0.4 voxel) and leaves it where y is its
  // normal (at +y: a blur across a face would thin a thin part); an oblique direction (y + z)/√2 shrinks it half as
  // much at +z (its tangent part is y/√2). Any length of direction is the same.
  const float s = 0.02f;
  const Eigen::Vector3f c (0.0113f, -0.0391f, 0.0207f);
  const SdfGrid none = cylinderWarmStart (Eigen::Vector3d::Zero (), s, c);
  const SdfGrid along = cylinderWarmStart (Eigen::Vector3d (2, 0, 0), s, c);
  const SdfGrid across = cylinderWarmStart (Eigen::Vector3d (0, 1, 0), s, c);
  const SdfGrid oblique = cylinderWarmStart (Eigen::Vector3d (0, 1, 1), s, c);
  const Eigen::Vector3f top = c + Eigen::Vector3f (0, 0, 6.5f * s), side = c + Eigen::Vector3f (0, 6.5f * s, 0);
  const float base_top = none.sample (top.data ()), base_side = none.sample (side.data ());
  EXPECT_NEAR (along.sample (top.data ()), base_top, 0.03f * s);
  EXPECT_NEAR (along.sample (side.data ()), base_side, 0.03f * s);
  const float shrink_top = across.sample (top.data ()) - base_top;
  EXPECT_GT (shrink_top, 0.2f * s);
  EXPECT_LT (shrink_top, 0.6f * s);
  EXPECT_NEAR (across.sample (side.data ()), base_side, 0.03f * s);
  const float shrink_oblique = oblique.sample (top.data ()) - base_top;
  EXPECT_NEAR (shrink_oblique, 0.5f * shrink_top, 0.1f * s);
  // A plate 4 voxels thick across the sweep (its normal the sweep's): blurred along its normal it would thin; tangent
  // only, its faces stay where the isotropic blur put them.
  const Eigen::Vector3f lo (-0.3013f, -0.2871f, 0.0207f);
  const SdfGrid plate = plateWarmStart (false, s, lo), plate_along = plateWarmStart (false, s, lo, 1.5, {0, 0, 1});
  for (const float z : {lo.z () - 0.5f * s, lo.z () + 3.5f * s, lo.z () + 1.5f * s})
  {
    const Eigen::Vector3f p (lo.x () + 14.5f * s, lo.y () + 14.5f * s, z);
    EXPECT_NEAR (plate_along.sample (p.data ()), plate.sample (p.data ()), 0.02f * s) << "z = " << z;
  }
  // Beyond the blur's reach (⌈3σ_extra⌉ + 3 = 10 cells) the values are the isotropic start's.
  const Eigen::Vector3f far = c + Eigen::Vector3f (0, 0, 18 * s);
  EXPECT_EQ (across.sample (far.data ()), none.sample (far.data ()));
}

TEST (GridField, BlurAlongTheSweepWritesEveryBandNodeFromTheValuesBeforeIt)
{
  // The blur keeps the band's new values in a list and writes them after every node is read: the result is that of
  // blurring from a copy of the grid, bit for bit, on one thread or two.
  const float s = 0.02f;
  const Eigen::Vector3f c (0.0113f, -0.0391f, 0.0207f);
  const SdfGrid start = cylinderWarmStart (Eigen::Vector3d::Zero (), s, c);
  const Eigen::Vector3d d (0.3, 1, 0.2);
  const double sigma = 1.5;
  SdfGrid expected = start;
  {
    const int r = int (std::ceil (3 * sigma));
    std::vector<float> w (2 * r + 1);
    float sum = 0;
    for (int i = -r; i <= r; ++i)
      sum += w[i + r] = float (std::exp (-0.5 * i * i / (sigma * sigma)));
    for (auto &x : w)
      x /= sum;
    const float reach = float ((r + 3) * start.cell);
    const Eigen::Vector3d step = d.normalized ();
    for (int k = 0; k < start.dims[2]; ++k)
      for (int j = 0; j < start.dims[1]; ++j)
        for (int i = 0; i < start.dims[0]; ++i)
        {
          const std::size_t node = start.index (i, j, k);
          if (std::fabs (start.values[node]) > reach)
            continue;
          const int ijk[3] = {i, j, k};
          Eigen::Vector3d nrm;
          for (int a = 0; a < 3; ++a)
          {
            int lo[3] = {i, j, k}, hi[3] = {i, j, k};
            lo[a] = std::max (0, ijk[a] - 1);
            hi[a] = std::min (start.dims[a] - 1, ijk[a] + 1);
            nrm[a] = start.values[start.index (hi[0], hi[1], hi[2])] - start.values[start.index (lo[0], lo[1], lo[2])];
          }
          if (nrm.norm () > 0)
            nrm.normalize ();
          const Eigen::Vector3d st = step - step.dot (nrm) * nrm;
          float acc = 0;
          for (int o = -r; o <= r; ++o)
          {
            const double x[3] = {i + o * st[0], j + o * st[1], k + o * st[2]};
            acc += w[o + r] * start.valueAtCell (x);
          }
          expected.values[node] = acc;
        }
  }
  for (const int threads : {1, 2})
  {
    SdfGrid got = start;
    blurAlongTangent (got, d, sigma, threads);
    ASSERT_EQ (got.values, expected.values) << threads << " thread(s)";
  }
  EXPECT_NE (expected.values, start.values);
}

TEST (GridField, TheTopologyChecksTrianglesAreTheMeshersCounted)
{
  // A sphere's distance rounded to half cells: many nodes exactly on the level, where marching cubes makes coincident
  // points. Without VTK's exact merge the weld merges them: the same vertices (as a set), faces and pieces.
  const int n = 24;
  const int dims[3] = {n, n, n};
  std::vector<float> values (std::size_t (n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        values[(std::size_t (k) * n + j) * n + i] =
            float (std::round (2 * (std::sqrt (double ((i - 11.3) * (i - 11.3) + (j - 12) * (j - 12) + (k - 11.7) * (k - 11.7))) - 7)) / 2);
  EXPECT_GT (std::count (values.begin (), values.end (), 0.f), 100);
  pcl::PolygonMesh merged;
  marchingCubes (values, dims, Eigen::Vector3d (0.5, -2, 1), 0.7, 0.0, 1.0, Eigen::Vector3d::Zero (), merged);
  const TriangleMesh a = TriangleMesh::fromPolygonMesh (merged);
  const TriangleMesh b = marchingCubesForCounts (values, dims, Eigen::Vector3d (0.5, -2, 1), 0.7, 0.0);
  ASSERT_GT (a.faces.size (), 100u);
  EXPECT_EQ (a.vertices.size (), b.vertices.size ());
  EXPECT_EQ (a.faces.size (), b.faces.size ());
  std::size_t pieces_a = 0, pieces_b = 0;
  componentLabels (a, pieces_a);
  componentLabels (b, pieces_b);
  EXPECT_EQ (pieces_a, 1u);
  EXPECT_EQ (pieces_b, pieces_a);
  auto sorted = [] (const TriangleMesh &m) {
    std::vector<std::array<float, 3>> v;
    for (const auto &p : m.vertices)
      v.push_back ({p.x, p.y, p.z});
    std::sort (v.begin (), v.end ());
    return v;
  };
  EXPECT_EQ (sorted (a), sorted (b));
}

TEST (GridField, TheWeldMapsEachVertexToTheFirstAtItsPositionAndKeepsTheOrder)
{
  // Vertices 0 = 3 = 5 (−0 and +0 alike), 1 = 4; the faces through the duplicates map to the first; the triangle that
  // collapses is dropped; the vertices faces use stay in their first order.
  TriangleMesh m;
  for (const auto &p : std::vector<std::array<float, 3>>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-0.f, 0, 0}, {1, 0, 0}, {0, -0.f, 0}, {0, 0, 1}})
    m.vertices.push_back (pcl::PointXYZ (p[0], p[1], p[2]));
  m.faces = {{{0, 1, 2}}, {{3, 4, 6}}, {{5, 2, 6}}, {{0, 3, 4}}};
  std::size_t merged = 0, degenerate = 0;
  const TriangleMesh w = weldMesh (m, 0.0, &merged, &degenerate);
  EXPECT_EQ (merged, 3u);
  EXPECT_EQ (degenerate, 1u);
  ASSERT_EQ (w.vertices.size (), 4u);
  EXPECT_EQ (w.vertices[3].z, 1.f);
  ASSERT_EQ (w.faces.size (), 3u);
  EXPECT_EQ (w.faces[1], (std::array<std::uint32_t, 3>{{0, 1, 3}}));
  EXPECT_EQ (w.faces[2], (std::array<std::uint32_t, 3>{{0, 2, 3}}));
}

namespace
{
/** Voxel centres (spacing s) of a block 16 × 16 × 8 voxels with a ring in the x-z plane standing on it: tube radius
  * `tube` voxels around a circle of radius 10 voxels; one piece of genus 1. */
PointMatrix
blockWithRing (double tube, float s)
{
  std::vector<Eigen::Vector3f> centres;
  for (int i = -20; i <= 20; ++i)
    for (int j = -10; j <= 10; ++j)
      for (int k = -8; k <= 26; ++k)
      {
        const bool block = std::abs (i) < 8 && std::abs (j) < 8 && k < 0;
        const double r = std::hypot (double (i), double (k) - 10.0);
        const bool ring = std::hypot (r - 10.0, double (j)) <= tube;
        if (block || ring)
          centres.push_back (s * Eigen::Vector3f (float (i), float (j), float (k)));
      }
  PointMatrix pts (Eigen::Index (centres.size ()), 3);
  for (std::size_t r = 0; r < centres.size (); ++r)
    pts.row (Eigen::Index (r)) = centres[r];
  return pts;
}
} // namespace

TEST (GridField, SmallerBlurWhereBothClosingsKeepAThinRingTheLargerBlurCuts)
{
  // The grid preset's blur (σ = 2 cells) cuts a ring 3 voxels thick; at σ = 1 both closings keep it (genus 1), so the
  // start takes blur 1. A ring 8 voxels thick survives blur 2: the start keeps it, as without grid_blur_min.
  const float s = 0.02f;
  SdfOptions o = SdfPresets::get ("grid");
  o.threads = 1;
  ASSERT_GT (o.grid.init_blur, o.grid.blur_min);
  ASSERT_GE (o.grid.blur_min, 0);
  for (const double tube : {1.5, 4.0})
  {
    SCOPED_TRACE ("tube radius " + std::to_string (tube) + " voxels");
    const PointMatrix pts = blockWithRing (tube, s);
    TrainingReport with, without;
    const SdfGrid g = GridPull (o).initialGrid (pts, nullptr, &with);
    SdfOptions off = o;
    off.grid.blur_min = -1;
    const SdfGrid h = GridPull (off).initialGrid (pts, nullptr, &without);
    EXPECT_EQ (zeroLevelTopology (g).pieces, 1u);
    EXPECT_EQ (zeroLevelTopology (g).genus (), 1);
    EXPECT_EQ (without.grid_blur_used, o.grid.init_blur);
    if (tube < 2)
    {
      EXPECT_EQ (zeroLevelTopology (h).genus (), 0) << "blur 2 no longer cuts the thin ring: the test proves nothing";
      EXPECT_EQ (with.grid_blur_used, o.grid.blur_min) << with.grid_close_choice;
      EXPECT_NE (with.grid_close_choice.find ("blur 1"), std::string::npos) << with.grid_close_choice;
    }
    else
    {
      EXPECT_EQ (with.grid_blur_used, o.grid.init_blur) << with.grid_close_choice;
      EXPECT_EQ (g.values, h.values);
    }
  }
}

TEST (GridField, ALargeLatticesStartBuiltAgainIsTheStartKept)
{
  // A large lattice frees the larger closing's start while the smaller is built and builds it again where it is
  // taken: with every lattice "large", the same start and report, whichever closing and blur are taken (a thin ring
  // the larger blur cuts, a thick one, a plate 4 voxels thick with 4-voxel holes that only the larger closing
  // bridges).
  const float s = 0.02f;
  SdfOptions o = SdfPresets::get ("grid");
  o.threads = 1;
  std::vector<PointMatrix> clouds{blockWithRing (1.5, s), blockWithRing (4.0, s)};
  {
    std::vector<Eigen::Vector3f> centres;
    const auto in_hole = [] (int i, int j) {
      for (const int ci : {12, 47})
        for (const int cj : {12, 47})
          if (i >= ci - 2 && i < ci + 2 && j >= cj - 2 && j < cj + 2)
            return true;
      return i >= 23 && i < 37 && j >= 23 && j < 37;
    };
    for (int i = 0; i < 60; ++i)
      for (int j = 0; j < 60; ++j)
        if (!in_hole (i, j))
          for (int k = 0; k < 4; ++k)
            centres.push_back (s * Eigen::Vector3f (float (i - 30), float (j - 30), float (k)));
    PointMatrix pts (Eigen::Index (centres.size ()), 3);
    for (std::size_t r = 0; r < centres.size (); ++r)
      pts.row (Eigen::Index (r)) = centres[r];
    clouds.push_back (pts);
  }
  std::set<double> closings;
  for (std::size_t c = 0; c < clouds.size (); ++c)
  {
    TrainingReport kept, rebuilt;
    const SdfGrid a = GridPull (o).initialGrid (clouds[c], nullptr, &kept);
    const std::size_t before = setLargeLatticeNodes (0);
    const SdfGrid b = GridPull (o).initialGrid (clouds[c], nullptr, &rebuilt);
    setLargeLatticeNodes (before);
    EXPECT_EQ (a.values, b.values) << "cloud " << c;
    EXPECT_EQ (kept.grid_close_choice, rebuilt.grid_close_choice);
    EXPECT_EQ (kept.grid_close_used, rebuilt.grid_close_used);
    EXPECT_EQ (kept.grid_blur_used, rebuilt.grid_blur_used);
    closings.insert (kept.grid_close_used);
  }
  EXPECT_EQ (closings.size (), 2u) << "one closing taken everywhere: the start built again is not tested";
}

TEST (GridField, AGridTooLargeIsRefusedWithItsSizeNotAnOverflow)
{
  // Two points 2e15 apart: 10^45 nodes. The message printed llround's overflow (-9223372036854775808 nodes).
  PointMatrix pts (12, 3);
  for (int i = 0; i < 12; ++i)
    pts.row (i) = Eigen::Vector3f (float (i % 3), float (i % 4), float (i % 5)) * 1e-3f;
  pts.row (0) = Eigen::Vector3f::Constant (-1e15f);
  pts.row (1) = Eigen::Vector3f::Constant (1e15f);
  SdfOptions o = SdfPresets::get ("grid");
  o.threads = 1;
  try
  {
    GridPull (o).initialGrid (pts);
    FAIL () << "no error";
  }
  catch (const std::invalid_argument &e)
  {
    const std::string what = e.what ();
    EXPECT_NE (what.find ("e+"), std::string::npos) << what;
    EXPECT_EQ (what.find ("-9223372036854775808"), std::string::npos) << what;
  }
}

TEST (GridField, TrainingOnSeveralThreadsGivesTheOneThreadsValues)
{
  // Each query's share is worked out on all threads and every node's sum is taken by one thread in the batch's order:
  // the trained grid is the same float for float on 1, 2 or 3 threads (3: stretches of unequal batches).
  const PointMatrix pts = blockWithRing (2.5, 0.02f);
  SdfOptions o = SdfPresets::get ("grid");
  o.schedule.iterations = 40;
  o.schedule.warmup_iterations = 5;
  ASSERT_GT (o.grid.lambda_smooth, 0) << "the smoothness's scatter is part of what is compared";
  const auto trained = [&] (int threads) {
    SdfOptions t = o;
    t.threads = threads;
    TrainingReport rep;
    return GridPull (t).train (pts, rep, [] (const TrainingProgress &) { return true; }, 1000);
  };
  o.threads = 1;
  const SdfGrid start = GridPull (o).initialGrid (pts);
  const SdfGrid one = trained (1);
  ASSERT_EQ (one.values.size (), start.values.size ());
  EXPECT_NE (one.values, start.values) << "training changed nothing: the test proves nothing";
  for (const int threads : {2, 3})
    EXPECT_EQ (trained (threads).values, one.values) << threads << " threads";
}
