// Surface distances: Chamfer, Hausdorff, AAD; sampling; the bounded exact search.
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

TEST (SurfaceDistance, ClosestPointNormalsOnFacesEdgesAndCornersAreTheirs)
{
  // The cube [0, 1]³, two outward triangles a face; each edge of a face lies in one of its triangles.
  TriangleMesh cube;
  for (int i = 0; i < 8; ++i)
    cube.vertices.push_back (pcl::PointXYZ (float (i & 1), float ((i >> 1) & 1), float ((i >> 2) & 1)));
  const std::uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto &q : quads)
  {
    cube.faces.push_back ({q[0], q[1], q[2]});
    cube.faces.push_back ({q[0], q[2], q[3]});
  }
  const PointToSurfaceDistance d (cube.toPolygonMesh ());
  Eigen::MatrixX3d x (3, 3), q, n;
  x.row (0) << 0.3, 0.6, 1.5;   // above the top face
  x.row (1) << 1.5, 1.5, 0.4;   // off the edge x = y = 1
  x.row (2) << 2.0, -1.0, 2.0;  // off the corner (1, 0, 1)
  d.closestPoints (x, q, n);
  EXPECT_NEAR ((q.row (0) - Eigen::RowVector3d (0.3, 0.6, 1.0)).norm (), 0.0, 1e-9);
  EXPECT_NEAR ((n.row (0) - Eigen::RowVector3d (0, 0, 1)).norm (), 0.0, 1e-9);
  EXPECT_NEAR ((q.row (1) - Eigen::RowVector3d (1, 1, 0.4)).norm (), 0.0, 1e-9);
  EXPECT_NEAR ((n.row (1) - Eigen::RowVector3d (1, 1, 0).normalized ()).norm (), 0.0, 1e-9);  // the two faces' mean
  EXPECT_NEAR ((q.row (2) - Eigen::RowVector3d (1, 0, 1)).norm (), 0.0, 1e-9);
  const Eigen::RowVector3d corner = n.row (2);  // the triangles meeting there, whichever the locator found first
  EXPECT_GT (corner.x (), 0.3);
  EXPECT_LT (corner.y (), -0.3);
  EXPECT_GT (corner.z (), 0.3);
  Eigen::MatrixX3d q2, n2;
  for (int run = 0; run < 5; ++run)  // the same every time (threads, VTK's parallel locator build)
  {
    const PointToSurfaceDistance again (cube.toPolygonMesh ());
    again.closestPoints (x, q2, n2);
    EXPECT_EQ (n2, n);
  }
}
