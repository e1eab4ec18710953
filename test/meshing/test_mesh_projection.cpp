// projectMeshOntoPoints: a mesh within a cell of its points is moved onto them — exactly where they are exact,
// averaging where they are noisy — without crossing a thin wall, without moving where there are no points, and
// without changing its connectivity.
#include "test_support.h"

#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/mesh/triangle_mesh.h>
#include <pcl_neural_sdf/meshing/mesh_projection.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

using namespace pcl_neural_sdf;
using namespace test_support;

namespace
{
/** n area-uniform points on the sphere of radius r about the origin with z above z_min, Gaussian noise σ per axis. */
PointMatrix
noisySphere (double r, double sigma, int n, double z_min = -1e9, unsigned seed = 3)
{
  std::mt19937 rng (seed);
  std::normal_distribution<double> g;
  PointMatrix m (n, 3);
  for (int i = 0; i < n;)
  {
    const Eigen::Vector3d p = r * Eigen::Vector3d (g (rng), g (rng), g (rng)).normalized ();
    if (p.z () <= z_min)
      continue;
    m.row (i++) = (p + sigma * Eigen::Vector3d (g (rng), g (rng), g (rng))).cast<float> ().transpose ();
  }
  return m;
}

/** Mean | |v| − r | over the mesh's vertices with z above z_min. */
double
meanRadialError (const pcl::PolygonMesh &mesh, double r, double z_min = -1e9)
{
  const TriangleMesh t = TriangleMesh::fromPolygonMesh (mesh);
  double sum = 0;
  std::size_t n = 0;
  for (const auto &p : t.vertices)
    if (p.z > z_min)
    {
      sum += std::fabs (double (p.getVector3fMap ().norm ()) - r);
      ++n;
    }
  return sum / double (n);
}
} // namespace

TEST (MeshProjection, AMeshOffItsExactPointsIsMovedOntoThemAndStaysClosed)
{
  // A sphere of radius 10 meshed at 10.15 on cells of 0.5 (a field's mesh a cell off and faceted), 20 000 exact points.
  const pcl::PolygonMesh start = meshOf ([] (const Eigen::Vector3d &p) { return p.norm () - 10.15; }, 11.0, 44);
  const PointMatrix pts = noisySphere (10.0, 0.0, 20000);
  const double before = meanRadialError (start, 10.0);
  ASSERT_GT (before, 0.1);
  pcl::PolygonMesh mesh = start;
  const MeshProjectionReport rep = projectMeshOntoPoints (mesh, pts);
  const double after = meanRadialError (mesh, 10.0);
  EXPECT_LT (after, 0.01) << "before " << before;
  EXPECT_EQ (rep.vertices_kept, 0u);
  EXPECT_EQ (rep.vertices_moved, TriangleMesh::fromPolygonMesh (start).vertices.size ());
  EXPECT_LT (rep.noise, 0.02) << "exact points";
  EXPECT_NEAR (rep.mean_move, 0.15, 0.05);
  EXPECT_EQ (mesh.polygons.size (), start.polygons.size ());
  const MeshTopology t = computeMeshTopology (mesh);
  EXPECT_TRUE (t.watertight);
  EXPECT_EQ (t.genus, 0);
  ASSERT_EQ (rep.radius_counts.size (), rep.radii.size ());
}

TEST (MeshProjection, NoisyPointsAreAveragedOverTheNeighbourhoodTheirNoiseNeeds)
{
  const pcl::PolygonMesh start = meshOf ([] (const Eigen::Vector3d &p) { return p.norm () - 10.1; }, 11.0, 44);
  const PointMatrix pts = noisySphere (10.0, 0.2, 20000);
  pcl::PolygonMesh mesh = start;
  const MeshProjectionReport rep = projectMeshOntoPoints (mesh, pts);
  EXPECT_NEAR (rep.noise, 0.2, 0.05) << "the noise along the normal";
  // The points' own mean |error| is 0.16; the projected surface averages many of them.
  EXPECT_LT (meanRadialError (mesh, 10.0), 0.04) << "before " << meanRadialError (start, 10.0);
  // Most vertices settle on the larger neighbourhoods: a sphere of radius 10 is flat at their scale.
  std::size_t large = 0;
  for (std::size_t j = rep.radii.size () / 2; j < rep.radii.size (); ++j)
    large += rep.radius_counts[j];
  EXPECT_GT (large, rep.vertices_moved / 2);
}

TEST (MeshProjection, AThinWallsOtherSideIsLeftOutAndWhereThereAreNoPointsNothingMoves)
{
  // A plate 1.2 thick (|z| ≤ 0.6, 30 × 30), points on its two faces only; a box mesh 0.1 too thick. The faces'
  // vertices go to their own side's points, not to the middle of both.
  std::mt19937 rng (5);
  std::uniform_real_distribution<double> u (-15, 15);
  PointMatrix pts (8000, 3);
  for (int i = 0; i < 8000; ++i)
    pts.row (i) << float (u (rng)), float (u (rng)), i % 2 ? 0.6f : -0.6f;
  const auto box = [] (const Eigen::Vector3d &p) {
    const Eigen::Vector3d q = p.cwiseAbs () - Eigen::Vector3d (16, 16, 0.7);
    return q.cwiseMax (0.0).norm () + std::min (q.maxCoeff (), 0.0);
  };
  pcl::PolygonMesh mesh = meshOf (box, 18.0, 180);
  projectMeshOntoPoints (mesh, pts);
  const TriangleMesh t = TriangleMesh::fromPolygonMesh (mesh);
  double worst = 0;
  for (const auto &p : t.vertices)
    if (std::fabs (p.x) < 12 && std::fabs (p.y) < 12)
      worst = std::max (worst, std::fabs (std::fabs (double (p.z)) - 0.6));
  EXPECT_LT (worst, 0.01) << "a face vertex pulled towards the other face";

  // Points on the upper half of a sphere: the lower half has none near it and stays where it was.
  const pcl::PolygonMesh start = meshOf ([] (const Eigen::Vector3d &p) { return p.norm () - 10.15; }, 11.0, 44);
  pcl::PolygonMesh cap = start;
  const MeshProjectionReport rep = projectMeshOntoPoints (cap, noisySphere (10.0, 0.0, 10000, 0.0));
  EXPECT_GT (rep.vertices_kept, rep.vertices_moved / 3);
  EXPECT_LT (meanRadialError (cap, 10.0, 1.0), 0.01);
  const TriangleMesh a = TriangleMesh::fromPolygonMesh (start), b = TriangleMesh::fromPolygonMesh (cap);
  for (std::size_t i = 0; i < a.vertices.size (); ++i)
  {
    if (a.vertices[i].z < -3)
    {
      ASSERT_EQ (a.vertices[i].getVector3fMap (), b.vertices[i].getVector3fMap ()) << "vertex " << i;
    }
  }
}

TEST (MeshProjection, TheResultDoesNotDependOnTheThreadsAndBadInputIsRefused)
{
  const pcl::PolygonMesh start = meshOf ([] (const Eigen::Vector3d &p) { return p.norm () - 10.1; }, 11.0, 44);
  const PointMatrix pts = noisySphere (10.0, 0.1, 10000);
  pcl::PolygonMesh one = start, two = start;
  MeshProjectionOptions o;
  o.threads = 1;
  projectMeshOntoPoints (one, pts, o);
  o.threads = 2;
  projectMeshOntoPoints (two, pts, o);
  EXPECT_EQ (one.cloud.data, two.cloud.data);

  pcl::PolygonMesh m = start;
  EXPECT_THROW (projectMeshOntoPoints (m, PointMatrix (0, 3)), std::invalid_argument);
  EXPECT_THROW (projectMeshOntoPoints (m, PointMatrix::Zero (5, 3)), std::invalid_argument) << "coincident points";
  PointMatrix with_nan = pts;
  with_nan (7, 1) = std::numeric_limits<float>::quiet_NaN ();
  EXPECT_THROW (projectMeshOntoPoints (m, with_nan), std::invalid_argument);
  o = MeshProjectionOptions ();
  o.max_radius = 1;
  EXPECT_THROW (projectMeshOntoPoints (m, pts, o), std::invalid_argument);
  o = MeshProjectionOptions ();
  o.confidence = 0;
  EXPECT_THROW (projectMeshOntoPoints (m, pts, o), std::invalid_argument);
  EXPECT_EQ (m.cloud.data, start.cloud.data) << "a refused call changes nothing";
}
