#pragma once

#include <pcl/PolygonMesh.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

namespace pcl_neural_sdf
{
/** The vertices and triangles of a pcl::PolygonMesh, decoded once and checked: what every algorithm of the library
  * reads instead of decoding mesh.cloud (a PCLPointCloud2 blob) itself. */
struct TriangleMesh
{
  pcl::PointCloud<pcl::PointXYZ> vertices;
  std::vector<std::array<std::uint32_t, 3>> faces;

  Eigen::Vector3d vertex (std::size_t i) const { return vertices[i].getVector3fMap ().cast<double> (); }

  /** Throws std::invalid_argument on an empty mesh (no vertices or no faces; allowed with `allow_empty`), a
    * non-finite vertex, a face that is not a triangle or an index beyond the vertices. */
  static TriangleMesh fromPolygonMesh (const pcl::PolygonMesh &mesh, bool allow_empty = false);
  /** x, y, z float vertices and the triangles; `header` is copied into the result. */
  pcl::PolygonMesh toPolygonMesh (const pcl::PCLHeader &header = pcl::PCLHeader ()) const;
};

/** The checks of TriangleMesh::fromPolygonMesh (what every mesh reader and evaluation runs on its input). */
void checkTriangleMesh (const pcl::PolygonMesh &mesh);
} // namespace pcl_neural_sdf
