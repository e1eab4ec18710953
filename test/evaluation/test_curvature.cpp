// Gaussian curvature: Gauss–Bonnet and the sphere.
#include "test_shapes.h"
#include "test_support.h"

#include <pcl_neural_sdf/evaluation/contour_overlap.h>
#include <pcl_neural_sdf/evaluation/gaussian_curvature.h>
#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/meshing/sdf_mesher.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <functional>

using namespace pcl_neural_sdf;
using namespace test_support;

TEST (EvaluationCurvature, GaussBonnetAndTheSphere)
{
  const double r = 2.0;
  const auto sphere = meshOf ([r] (const Eigen::Vector3d &p) { return p.norm () - r; }, 2.5, 60);
  const auto g = computeGaussianCurvature (sphere);
  EXPECT_NEAR (g.total_deficit, 2 * M_PI * 2, 1e-6);
  // K ≈ 1/r² = 0.25: the median per vertex, and the area-weighted mean exactly (Σ deficit / area = 4π / 4πr²).
  const auto s = summarise (g.curvature);
  EXPECT_NEAR (s.median, 1 / (r * r), 0.03);
  EXPECT_NEAR (g.angle_deficit.sum () / g.mixed_area.sum (), 1 / (r * r), 0.005);
  const auto torus = meshOf ([] (const Eigen::Vector3d &p) { return torusSdf (p, 1.0, 0.4); }, 1.6);
  EXPECT_NEAR (computeGaussianCurvature (torus).total_deficit, 0.0, 1e-6);
  const auto open = computeGaussianCurvature (openCylinder (1.0, 2.0, 32, 8));
  EXPECT_NEAR (open.total_deficit, 0.0, 1e-6);  // 2πχ with χ = 0, boundary vertices counted with π − Σθ
  // Ball curvature on the sphere scaled to unit size (radius 0.5 ⇒ K = 4): ≈ 4 for a small ball.
  const auto balls = ballCurvature (sphere, {0.05, 0.1});
  ASSERT_EQ (balls.size (), 2u);
  EXPECT_NEAR (summarise (balls[1]).median, 4.0, 0.4);
  // Density estimate: integrates to about 1.
  const auto d = summarise (balls[0]);
  double integral = 0;
  for (std::size_t k = 1; k < d.kde_x.size (); ++k)
    integral += 0.5 * (d.kde_density[k] + d.kde_density[k - 1]) * (d.kde_x[k] - d.kde_x[k - 1]);
  EXPECT_NEAR (integral, 1.0, 0.05);
}
