// Internal: VTK flying-edges marching cubes of a dense float volume → welded, outward-oriented pcl::PolygonMesh.
#pragma once

#include <pcl/PolygonMesh.h>

#include <Eigen/Core>

#include <vector>

namespace pcl_neural_sdf
{
/** values: dims[0]×dims[1]×dims[2], x fastest; node (i,j,k) at origin + (i,j,k)·spacing. Vertices are written as
  * v·out_scale + out_offset. Triangles are flipped when needed so the enclosed signed volume is positive. Without
  * `merge_exact` VTK's merge of coincident points is skipped: the weld that follows merges them too, so the counts
  * (vertices, faces, pieces) are the same, in another vertex order, and a 10⁶-triangle surface is 0.25 s faster. */
void marchingCubes (const std::vector<float> &values, const int dims[3], const Eigen::Vector3d &origin, double spacing,
                    double iso, double out_scale, const Eigen::Vector3d &out_offset, pcl::PolygonMesh &mesh,
                    bool merge_exact = true);
} // namespace pcl_neural_sdf
