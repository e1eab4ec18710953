// Evaluation with analytic answers: topology of classic surfaces, Gauss–Bonnet, a sphere's curvature, IoU/Dice.
#include "test_shapes.h"

#include <pcl_neural_sdf/evaluation/contour_overlap.h>
#include <pcl_neural_sdf/evaluation/gaussian_curvature.h>
#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/meshing/sdf_mesher.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <functional>

using namespace pcl_neural_sdf;

namespace
{
using Sdf = std::function<double (const Eigen::Vector3d &)>;

pcl::PolygonMesh
meshOf (const Sdf &f, double half, int resolution = 80)
{
  SdfMesher m;
  m.setResolution (resolution);
  pcl::PolygonMesh mesh;
  m.extract (
      [&] (const float *x, std::size_t n, float *out) {
        for (std::size_t i = 0; i < n; ++i)
          out[i] = float (f (Eigen::Vector3d (x[3 * i], x[3 * i + 1], x[3 * i + 2])));
      },
      Eigen::Vector3d::Constant (-half), Eigen::Vector3d::Constant (half), mesh);
  return mesh;
}

double
torusSdf (const Eigen::Vector3d &p, double R, double r)
{
  return std::hypot (std::hypot (p.x (), p.y ()) - R, p.z ()) - r;
}

/** An open cylinder (no caps) of radius r, height h, n segments around, m rings. */
pcl::PolygonMesh
openCylinder (double r, double h, int n, int m)
{
  pcl::PointCloud<pcl::PointXYZ> v;
  for (int j = 0; j <= m; ++j)
    for (int i = 0; i < n; ++i)
      v.push_back (pcl::PointXYZ (float (r * std::cos (2 * M_PI * i / n)), float (r * std::sin (2 * M_PI * i / n)), float (h * j / m)));
  pcl::PolygonMesh mesh;
  pcl::toPCLPointCloud2 (v, mesh.cloud);
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < n; ++i)
    {
      const int a = j * n + i, b = j * n + (i + 1) % n, c = a + n, d = b + n;
      for (const auto &tri : {std::array<int, 3>{a, b, d}, std::array<int, 3>{a, d, c}})
      {
        pcl::Vertices t;
        t.vertices.assign (tri.begin (), tri.end ());
        mesh.polygons.push_back (t);
      }
    }
  return mesh;
}
} // namespace

TEST (EvaluationTopology, CubeTorusDoubleTorusTwoSpheresOpenCylinder)
{
  const auto cube = meshOf ([] (const Eigen::Vector3d &p) { return p.cwiseAbs ().maxCoeff () - 1.0; }, 1.5, 30);
  auto t = computeMeshTopology (cube);
  EXPECT_EQ (t.euler_characteristic, 2);
  EXPECT_EQ (t.genus, 0);
  EXPECT_NEAR (t.volume, 8.0, 0.2);  // marching cubes (0.1 cells) bevels the 12 edges

  const auto torus = meshOf ([] (const Eigen::Vector3d &p) { return torusSdf (p, 1.0, 0.4); }, 1.6);
  t = computeMeshTopology (torus);
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (t.genus, 1);
  EXPECT_EQ (t.euler_characteristic, 0);

  const auto double_torus = meshOf (
      [] (const Eigen::Vector3d &p) {
        return std::min (torusSdf (p - Eigen::Vector3d (-0.9, 0, 0), 0.8, 0.3), torusSdf (p - Eigen::Vector3d (0.9, 0, 0), 0.8, 0.3));
      },
      2.0, 120);
  t = computeMeshTopology (double_torus);
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (t.genus, 2);
  EXPECT_EQ (t.euler_characteristic, -2);

  const auto two = meshOf (
      [] (const Eigen::Vector3d &p) {
        return std::min ((p - Eigen::Vector3d (-0.8, 0, 0)).norm () - 0.5, (p - Eigen::Vector3d (0.8, 0, 0)).norm () - 0.5);
      },
      1.5, 60);
  t = computeMeshTopology (two);
  EXPECT_EQ (t.components, 2u);
  EXPECT_EQ (t.genus, 0);
  EXPECT_EQ (t.euler_characteristic, 4);

  t = computeMeshTopology (openCylinder (1.0, 2.0, 32, 8));
  EXPECT_EQ (t.boundary_loops, 2u);
  EXPECT_EQ (t.genus, 0);
  EXPECT_EQ (t.euler_characteristic, 0);
  EXPECT_FALSE (t.watertight);
}

TEST (EvaluationTopology, LargestComponentsKeepTheBiggestPiecesWhole)
{
  // A torus, a large sphere and a small one: by faces (area) the sphere of radius 1.1 comes first, then the torus.
  const auto mesh = meshOf (
      [] (const Eigen::Vector3d &p) {
        return std::min ({torusSdf (p, 1.0, 0.3), (p - Eigen::Vector3d (2.6, 0, 0)).norm () - 1.1,
                          (p - Eigen::Vector3d (-2.2, 0, 0)).norm () - 0.2});
      },
      4.0, 160);
  const auto all = computeMeshTopology (mesh);
  ASSERT_EQ (all.components, 3u);
  std::vector<std::size_t> faces = all.component_faces;
  std::sort (faces.rbegin (), faces.rend ());

  auto t = computeMeshTopology (largestComponents (mesh, 1));
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (t.faces, faces[0]);
  EXPECT_EQ (t.genus, 0);  // the large sphere
  EXPECT_TRUE (t.watertight);

  t = computeMeshTopology (largestComponents (mesh, 2));
  EXPECT_EQ (t.components, 2u);
  EXPECT_EQ (t.faces, faces[0] + faces[1]);
  EXPECT_EQ (t.genus, 1);  // + the torus
  EXPECT_EQ (t.vertices + (all.faces - t.faces) / 2 + 2, all.vertices);  // the small sphere's V = F/2 + 2 dropped

  EXPECT_EQ (computeMeshTopology (largestComponents (mesh, 5)).faces, all.faces);
}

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

TEST (EvaluationOverlap, CircleAgainstAShiftedCircle)
{
  // A long closed cylinder along z (radius 20 px-units), cut by the image plane z = 0; the mask is the same circle
  // shifted by d = 10 pixels. Lens area of two circles: 2R²acos(d/2R) − (d/2)√(4R² − d²).
  const double R = 20.0, d = 10.0;
  const auto cyl = meshOf ([R] (const Eigen::Vector3d &p) { return std::max (std::hypot (p.x (), p.y ()) - R, std::fabs (p.z ()) - 30.0); }, 35.0, 140);
  TrackedSequence seq;
  seq.width = 100;
  seq.height = 80;
  TrackedFrame f;
  f.pixels.assign (std::size_t (seq.width) * seq.height, 0);
  // Image pixel (x, y) ↦ mesh (x − 50, y − 40, 0): the circle centre at pixel (50, 40).
  Eigen::Matrix4d p2t = Eigen::Matrix4d::Identity ();
  p2t.topRightCorner<3, 1> () = Eigen::Vector3d (-50, -40, 0);
  f.transforms["ProbeToTracker"] = p2t;
  for (int y = 0; y < seq.height; ++y)
    for (int x = 0; x < seq.width; ++x)
      if (std::hypot (x - 50 - d, y - 40) < R)
        f.pixels[std::size_t (y) * seq.width + x] = 1;
  seq.frames.push_back (f);
  MaskToPointCloud m;  // ImageToProbe = identity: 1 pixel = 1 unit
  const auto r = contourOverlap (cyl, seq, m);
  ASSERT_EQ (r.frames.size (), 1u);
  const double area = M_PI * R * R, lens = 2 * R * R * std::acos (d / (2 * R)) - (d / 2) * std::sqrt (4 * R * R - d * d);
  EXPECT_NEAR (r.iou, lens / (2 * area - lens), 0.02);
  EXPECT_NEAR (r.dice, lens / area, 0.02);
  EXPECT_NEAR (double (r.frames[0].mesh_pixels), area, 0.02 * area);
  // The same circle: IoU = Dice ≈ 1.
  for (int y = 0; y < seq.height; ++y)
    for (int x = 0; x < seq.width; ++x)
      seq.frames[0].pixels[std::size_t (y) * seq.width + x] = std::hypot (x - 50, y - 40) < R;
  const auto same = contourOverlap (cyl, seq, m);
  EXPECT_GT (same.iou, 0.97);
}
