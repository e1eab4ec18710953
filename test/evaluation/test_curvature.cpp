// Gaussian curvature: Gauss–Bonnet and the sphere.
#include "test_shapes.h"
#include "test_support.h"

#include <pcl_neural_sdf/evaluation/contour_overlap.h>
#include <pcl_neural_sdf/evaluation/curvature_report.h>
#include <pcl_neural_sdf/evaluation/gaussian_curvature.h>
#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/meshing/sdf_mesher.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <fstream>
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

TEST (EvaluationCurvature, TheReportsTablesReadBackAndBadRadiiOrFilesAreErrors)
{
  const auto sphere = meshOf ([] (const Eigen::Vector3d &p) { return p.norm () - 2.0; }, 2.5, 40);
  const CurvatureReport r = curvatureReport (sphere, {0.05, 0.1});
  ASSERT_EQ (r.labels, (std::vector<std::string>{"vertex", "0.05", "0.1"}));
  EXPECT_EQ (r.euler_characteristic, 2);
  EXPECT_NEAR (r.summaries[2].median, 4.0, 0.4);  // unit-size sphere: K = 1 / 0.5²
  const std::string summary = curvatureSummaryCsv (r);
  EXPECT_EQ (summary.substr (0, summary.find ('\n')), "radius,mean,median,q1,q3,iqr");
  EXPECT_EQ (std::count (summary.begin (), summary.end (), '\n'), 4);
  const std::string vertices = vertexCurvatureCsv (r);
  EXPECT_EQ (std::size_t (std::count (vertices.begin (), vertices.end (), '\n')), r.vertex.vertices.size () + 1);
  EXPECT_NE (curvatureSummaryJson (r).str ().find ("\"0.1\": {"), std::string::npos);

  const std::string kde = tempPath ("kde.csv");
  std::ofstream (kde) << curvatureDensityCsv (r);
  const CurvatureDensities d = readCurvatureDensityCsv (kde);
  ASSERT_EQ (d.labels, r.labels);
  for (std::size_t i = 0; i < d.labels.size (); ++i)
  {
    ASSERT_EQ (d.x[i].size (), r.summaries[i].kde_x.size ());
    EXPECT_NEAR (d.density[i][7], r.summaries[i].kde_density[7], 1e-5 * (1 + r.summaries[i].kde_density[7]));
  }

  EXPECT_THROW (curvatureReport (sphere, {}), std::invalid_argument);
  EXPECT_THROW (checkBallRadii ({0.1, 0.6}), std::invalid_argument);
  EXPECT_THROW (checkBallRadii ({-0.1}), std::invalid_argument);
  const std::string bad = tempPath ("bad_kde.csv");
  std::ofstream (bad) << "radius,x,density\n0.1,1,2\n0.1,1\n";
  try
  {
    readCurvatureDensityCsv (bad);
    ADD_FAILURE () << "a short line was read";
  }
  catch (const std::runtime_error &e)
  {
    EXPECT_NE (std::string (e.what ()).find (bad + ": line 3"), std::string::npos) << e.what ();
  }
  std::ofstream (bad) << "x,y\n";
  EXPECT_THROW (readCurvatureDensityCsv (bad), std::runtime_error);
  EXPECT_THROW (readCurvatureDensityCsv (tempPath ("missing_kde.csv")), std::runtime_error);
}
