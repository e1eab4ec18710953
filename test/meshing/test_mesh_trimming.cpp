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
