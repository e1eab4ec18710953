#include <pcl_neural_sdf/mesh/triangle_mesh.h>

#include <pcl/conversions.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace pcl_neural_sdf
{
TriangleMesh
TriangleMesh::fromPolygonMesh (const pcl::PolygonMesh &mesh, bool allow_empty)
{
  TriangleMesh m;
  // (PCL's conversion of an empty cloud takes &cloud[0] of an empty vector: checked first.)
  if (std::size_t (mesh.cloud.width) * mesh.cloud.height == 0 || mesh.polygons.empty ())
  {
    if (!allow_empty)
      throw std::invalid_argument ("the mesh is empty (no vertices or no faces)");
    if (std::size_t (mesh.cloud.width) * mesh.cloud.height == 0)
      return m;
  }
  pcl::fromPCLPointCloud2 (mesh.cloud, m.vertices);
  if (m.vertices.empty () && !allow_empty)
    throw std::invalid_argument ("the mesh is empty (no vertices or no faces)");
  for (const auto &p : m.vertices)
    if (!std::isfinite (p.x) || !std::isfinite (p.y) || !std::isfinite (p.z))
      throw std::invalid_argument ("the mesh has a non-finite vertex");
  m.faces.resize (mesh.polygons.size ());
  for (std::size_t t = 0; t < mesh.polygons.size (); ++t)
  {
    const auto &f = mesh.polygons[t];
    if (f.vertices.size () != 3)
      throw std::invalid_argument ("the mesh has a face with " + std::to_string (f.vertices.size ()) +
                                   " vertices; only triangles are supported");
    for (int c = 0; c < 3; ++c)
    {
      if (f.vertices[c] < 0 || std::size_t (f.vertices[c]) >= m.vertices.size ())
        throw std::invalid_argument ("a face references vertex " + std::to_string (f.vertices[c]) + " of " +
                                     std::to_string (m.vertices.size ()));
      m.faces[t][c] = std::uint32_t (f.vertices[c]);
    }
  }
  return m;
}

pcl::PolygonMesh
TriangleMesh::toPolygonMesh (const pcl::PCLHeader &header) const
{
  pcl::PolygonMesh out;
  if (!vertices.empty ())  // (PCL's conversion takes &cloud[0])
    pcl::toPCLPointCloud2 (vertices, out.cloud);
  out.header = header;
  out.polygons.resize (faces.size ());
  for (std::size_t t = 0; t < faces.size (); ++t)
    out.polygons[t].vertices = {pcl::index_t (faces[t][0]), pcl::index_t (faces[t][1]), pcl::index_t (faces[t][2])};
  return out;
}

void
checkTriangleMesh (const pcl::PolygonMesh &mesh)
{
  TriangleMesh::fromPolygonMesh (mesh);
}
} // namespace pcl_neural_sdf
