#pragma once

#include <pcl_neural_sdf/mesh/triangle_mesh.h>

#include <Eigen/Core>

namespace pcl_neural_sdf
{
/** The generalised winding number of `p` with respect to the triangles (Jacobson et al. 2013): the sum of their
  * signed solid angles over 4π, by Van Oosterom and Strackee's formula. For a closed, consistently outward-oriented
  * mesh it is 1 inside and 0 outside, whatever the mesh's sharp edges and thin parts, which makes it the reference
  * for inside/outside; it costs one solid angle per triangle, so it checks a few thousand points, not a volume. */
double windingNumber (const TriangleMesh &mesh, const Eigen::Vector3d &p);
} // namespace pcl_neural_sdf
