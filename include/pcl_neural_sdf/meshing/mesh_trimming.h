/*
 * pcl_neural_sdf — neural implicit surface reconstruction for freehand 3D ultrasound.
 * BSD-3-Clause.
 */
#pragma once

#include <pcl_neural_sdf/mesh/point_matrix.h>

#include <pcl/PolygonMesh.h>

#include <cstddef>

namespace pcl_neural_sdf
{
/** What trimMeshToPoints removed. */
struct MeshTrimReport
{
  std::size_t faces_removed = 0;
  std::size_t faces_kept = 0;
  std::size_t non_manifold_faces_removed = 0;  ///< of faces_removed: the smaller fans at vertices the cut left non-manifold
  double max_distance = 0;  ///< the distance used, the mesh's units
};

/** Removes the faces of `mesh` whose centroid is farther than `max_distance` from every point (the mesh's units and
  * frame), then at each vertex the cut left non-manifold (fans of faces touching only there) all but the largest fan,
  * and the vertices no face uses any more: a surface learned from an open scan (one view of an object, a wall,
  * a patch of terrain) extends past the data, and what it invents there is cut off, leaving an open mesh over what was
  * seen. A mesh of a closed scan that follows the data loses nothing. Throws std::invalid_argument on no points or a
  * distance that is not positive and finite. */
MeshTrimReport trimMeshToPoints (pcl::PolygonMesh &mesh, const PointMatrix &points, double max_distance);

} // namespace pcl_neural_sdf
