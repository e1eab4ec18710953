#pragma once

#include <pcl_neural_sdf/mesh/triangle_mesh.h>

#include <pcl/PolygonMesh.h>

#include <cstddef>

namespace pcl_neural_sdf
{
/** Merges vertices at identical positions (or within `tolerance`: same cell of a grid of that size), drops faces
  * that become degenerate and vertices no face uses (the others keep their order). `merged` and `degenerate` count
  * what was merged and dropped. Throws std::invalid_argument like TriangleMesh::fromPolygonMesh (an empty mesh is
  * allowed and stays empty). */
TriangleMesh weldMesh (const TriangleMesh &mesh, double tolerance = 0.0, std::size_t *merged = nullptr,
                       std::size_t *degenerate = nullptr);
pcl::PolygonMesh weldMesh (const pcl::PolygonMesh &mesh, double tolerance = 0.0, std::size_t *merged = nullptr,
                           std::size_t *degenerate = nullptr);
} // namespace pcl_neural_sdf
