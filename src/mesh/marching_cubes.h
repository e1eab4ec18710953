// Internal: VTK flying-edges marching cubes of a dense float volume → welded, outward-oriented pcl::PolygonMesh.
#pragma once

#include <pcl_neural_sdf/mesh/triangle_mesh.h>

#include <pcl/PolygonMesh.h>

#include <Eigen/Core>

#include <vector>

namespace pcl_neural_sdf
{
/** values: dims[0]×dims[1]×dims[2], x fastest; node (i,j,k) at origin + (i,j,k)·spacing. Vertices are written as
  * v·out_scale + out_offset. Triangles are flipped when needed so the enclosed signed volume is positive. */
void marchingCubes (const std::vector<float> &values, const int dims[3], const Eigen::Vector3d &origin, double spacing,
                    double iso, double out_scale, const Eigen::Vector3d &out_offset, pcl::PolygonMesh &mesh);

/** The same surface's welded triangles for counting them (vertices, faces, pieces: those of marchingCubes's mesh),
  * in another vertex order and orientation: without VTK's merge of coincident points (the weld merges them too),
  * the orientation and the pcl::PolygonMesh (a triangle's own vector). On a 10⁶-triangle lattice surface 0.25 s
  * instead of 0.8 s. */
TriangleMesh marchingCubesForCounts (const std::vector<float> &values, const int dims[3], const Eigen::Vector3d &origin,
                                     double spacing, double iso);
} // namespace pcl_neural_sdf
