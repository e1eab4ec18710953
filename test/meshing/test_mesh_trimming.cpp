// trimMeshToPoints: the faces of a mesh beyond a distance of every point go, with the vertices only they used; a mesh
// that follows its points loses nothing.
#include "test_support.h"

#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/mesh/triangle_mesh.h>
#include <pcl_neural_sdf/meshing/mesh_trimming.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

using namespace pcl_neural_sdf;
using namespace test_support;

namespace
{
/** Points on the sphere of radius r about the origin with z above `z_min`. */
PointMatrix
spherePoints (double r, double z_min, int n)
{
  std::mt19937 rng (7);
  std::normal_distribution<double> g;
  std::vector<Eigen::Vector3d> kept;
  while (int (kept.size ()) < n)
  {
    const Eigen::Vector3d p = r * Eigen::Vector3d (g (rng), g (rng), g (rng)).normalized ();
    if (p.z () > z_min)
      kept.push_back (p);
  }
  PointMatrix m (n, 3);
  for (int i = 0; i < n; ++i)
    m.row (i) = kept[std::size_t (i)].cast<float> ().transpose ();
  return m;
}
} // namespace

TEST (MeshTrimming, AnOpenScansBlobIsCutBackToTheDataAndAClosedOneIsKeptWhole)
{
  const Sdf sphere = [] (const Eigen::Vector3d &p) { return p.norm () - 0.8; };
  const pcl::PolygonMesh closed = meshOf (sphere, 1.0, 40, false);
  ASSERT_TRUE (computeMeshTopology (closed).watertight);
  const std::size_t faces = closed.polygons.size ();

  // Points over the whole sphere: every face is near one.
  pcl::PolygonMesh whole = closed;
  MeshTrimReport rep = trimMeshToPoints (whole, spherePoints (0.8, -1.0, 20000), 0.1);
  EXPECT_EQ (rep.faces_removed, 0u);
  EXPECT_EQ (rep.faces_kept, faces);
  EXPECT_EQ (whole.polygons.size (), faces);

  // Points on the upper half only: the lower half goes, the upper stays; one open piece, no unused vertex left.
  pcl::PolygonMesh cap = closed;
  rep = trimMeshToPoints (cap, spherePoints (0.8, 0.0, 10000), 0.1);
  EXPECT_GT (rep.faces_removed, faces / 3);
  EXPECT_GT (rep.faces_kept, faces / 3);
  EXPECT_EQ (cap.polygons.size (), rep.faces_kept);
  const TriangleMesh t = TriangleMesh::fromPolygonMesh (cap);
  for (std::size_t i = 0; i < t.vertices.size (); ++i)
    EXPECT_GT (t.vertex (i).z (), -0.2) << i;
  std::vector<int> used (t.vertices.size (), 0);
  for (const auto &f : t.faces)
    for (auto v : f)
      used[v] = 1;
  EXPECT_EQ (std::count (used.begin (), used.end (), 0), 0);
  const MeshTopology topo = computeMeshTopology (cap);
  EXPECT_EQ (topo.components, 1u);
  EXPECT_GT (topo.boundary_edges, 0u);
  EXPECT_FALSE (topo.watertight);

  EXPECT_THROW (trimMeshToPoints (cap, PointMatrix (0, 3), 0.1), std::invalid_argument);
  EXPECT_THROW (trimMeshToPoints (cap, spherePoints (0.8, 0.0, 10), 0.0), std::invalid_argument);
  EXPECT_THROW (trimMeshToPoints (cap, spherePoints (0.8, 0.0, 10), std::nan ("")), std::invalid_argument);
}

TEST (MeshTrimming, AVertexTheCutLeavesNonManifoldKeepsOnlyItsLargestFan)
{
  // Two fans touching at the origin only (a bowtie: what a cut next to a vertex leaves) and a face far from the data:
  // the far face goes, then the smaller fan, and the mesh is a manifold with boundary.
  TriangleMesh m;
  for (const auto &v : {Eigen::Vector3f (0, 0, 0), Eigen::Vector3f (1, 0, 0), Eigen::Vector3f (1, 1, 0), Eigen::Vector3f (0, 1, 0),
                        Eigen::Vector3f (-1, 0, 0), Eigen::Vector3f (-1, -1, 0), Eigen::Vector3f (0, 0, 10),
                        Eigen::Vector3f (1, 0, 10), Eigen::Vector3f (0, 1, 10)})
    m.vertices.push_back (pcl::PointXYZ (v.x (), v.y (), v.z ()));
  m.faces = {{0, 1, 2}, {0, 2, 3}, {0, 4, 5}, {6, 7, 8}};
  pcl::PolygonMesh mesh = m.toPolygonMesh ();
  ASSERT_EQ (computeMeshTopology (mesh).non_manifold_vertices, 1u);
  PointMatrix points (0, 3);
  for (const auto &f : {m.faces[0], m.faces[1], m.faces[2]})  // points on the three faces near the origin
    for (int a = 0; a <= 4; ++a)
      for (int b = 0; a + b <= 4; ++b)
      {
        const Eigen::Vector3f p = m.vertices[f[0]].getVector3fMap () +
                                  0.25f * (a * (m.vertices[f[1]].getVector3fMap () - m.vertices[f[0]].getVector3fMap ()) +
                                           b * (m.vertices[f[2]].getVector3fMap () - m.vertices[f[0]].getVector3fMap ()));
        points.conservativeResize (points.rows () + 1, 3);
        points.row (points.rows () - 1) = p.transpose ();
      }
  const MeshTrimReport rep = trimMeshToPoints (mesh, points, 0.5);
  EXPECT_EQ (rep.faces_removed, 2u);
  EXPECT_EQ (rep.non_manifold_faces_removed, 1u);
  EXPECT_EQ (rep.faces_kept, 2u);
  const MeshTopology t = computeMeshTopology (mesh);
  EXPECT_EQ (t.non_manifold_vertices, 0u);
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (mesh.polygons.size (), 2u);
}
