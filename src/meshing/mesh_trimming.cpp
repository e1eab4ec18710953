#include <pcl_neural_sdf/meshing/mesh_trimming.h>
#include <pcl_neural_sdf/mesh/triangle_mesh.h>

#include <pcl/kdtree/kdtree_flann.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

namespace pcl_neural_sdf
{
MeshTrimReport
trimMeshToPoints (pcl::PolygonMesh &mesh, const PointMatrix &points, double max_distance)
{
  if (points.rows () == 0)
    throw std::invalid_argument ("trimming a mesh to the data needs points");
  if (!(max_distance > 0) || !std::isfinite (max_distance))
    throw std::invalid_argument ("the trimming distance must be positive and finite");
  MeshTrimReport rep;
  rep.max_distance = max_distance;
  const TriangleMesh in = TriangleMesh::fromPolygonMesh (mesh, true);
  if (in.faces.empty ())
    return rep;
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
  cloud->resize (std::size_t (points.rows ()));
  for (Eigen::Index i = 0; i < points.rows (); ++i)
    (*cloud)[std::size_t (i)] = pcl::PointXYZ (points (i, 0), points (i, 1), points (i, 2));
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud (cloud);
  const float limit = float (max_distance * max_distance);
  std::vector<int> index (1);
  std::vector<float> sq (1);
  TriangleMesh out;
  std::vector<std::uint32_t> renumber (in.vertices.size (), std::numeric_limits<std::uint32_t>::max ());
  for (const auto &f : in.faces)
  {
    const Eigen::Vector3d c = (in.vertex (f[0]) + in.vertex (f[1]) + in.vertex (f[2])) / 3.0;
    const pcl::PointXYZ q (float (c.x ()), float (c.y ()), float (c.z ()));
    if (tree.nearestKSearch (q, 1, index, sq) < 1 || sq[0] > limit)
    {
      ++rep.faces_removed;
      continue;
    }
    std::array<std::uint32_t, 3> g;
    for (int k = 0; k < 3; ++k)
    {
      std::uint32_t &r = renumber[f[k]];
      if (r == std::numeric_limits<std::uint32_t>::max ())
      {
        r = std::uint32_t (out.vertices.size ());
        out.vertices.push_back (in.vertices[f[k]]);
      }
      g[k] = r;
    }
    out.faces.push_back (g);
  }
  rep.faces_kept = out.faces.size ();
  if (rep.faces_removed > 0)
    mesh = out.toPolygonMesh (mesh.header);
  return rep;
}

} // namespace pcl_neural_sdf
