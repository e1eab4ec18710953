// The grid field (FieldType::Grid): its hand-written loss derivatives, the distance transform of its warm start, and
// its LibTorch module against the plain C++ interpolation. Internal headers, like test_losses.
#include "sdf/grid_pull.h"
#include "sdf/grid_sdf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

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
    NeuralSdfOptions o = NeuralSdfOptions::preset ("grid");
    o.padding = padding;
    o.grid_init_blur = 0;
    o.grid_close = 0;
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
plateWarmStart (bool blur_occupancy, float s, const Eigen::Vector3f &lo)
{
  const int n[3] = {30, 30, 4};
  const PointMatrix pts = voxelBox (n, s, lo);
  NeuralSdfOptions o = NeuralSdfOptions::preset ("grid");
  o.threads = 1;
  o.grid_blur_occupancy = blur_occupancy;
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
  ASSERT_GT (NeuralSdfOptions::preset ("grid").grid_init_blur, 0);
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
