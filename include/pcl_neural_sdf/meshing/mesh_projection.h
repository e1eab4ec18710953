/*
 * pcl_neural_sdf — neural implicit surface reconstruction for freehand 3D ultrasound.
 * BSD-3-Clause.
 */
#pragma once

#include <pcl_neural_sdf/mesh/point_matrix.h>

#include <pcl/PolygonMesh.h>

#include <cstddef>
#include <vector>

namespace pcl_neural_sdf
{
/** Settings of projectMeshOntoPoints; radii in point spacings (the mean distance of a point to its nearest other). */
struct MeshProjectionOptions
{
  /** Γ of the intersection-of-confidence-intervals rule: a larger neighbourhood is taken while its height estimate
    * ± Γ standard deviations still overlaps those of every smaller one. Larger: smoother, more rounding. */
  double confidence = 1.5;
  double min_radius = 3.0;    ///< the smallest neighbourhood tried
  double max_radius = 15.0;   ///< the largest neighbourhood tried
  double radius_step = 1.4;   ///< each neighbourhood this many times the one before
  int min_neighbours = 15;    ///< fewer points in a neighbourhood: it is not tried (a quadratic has 6 coefficients)
  int threads = 0;            ///< 0 = all cores

  /** Throws std::invalid_argument naming the first setting out of range. */
  void validate () const;
};

/** What projectMeshOntoPoints did. */
struct MeshProjectionReport
{
  std::size_t vertices_moved = 0;
  std::size_t vertices_kept = 0;  ///< not moved: too few points around them, or all on one side (the data's edge)
  double spacing = 0;             ///< the points' mean nearest-neighbour distance, the mesh's units
  double noise = 0;               ///< the points' estimated noise along the surface normal (robust σ), the mesh's units
  double slab = 0;                ///< points farther than this along a vertex's normal are not its surface's
  double mean_move = 0;           ///< mean |displacement| of the vertices moved
  double max_move = 0;
  std::vector<double> radii;      ///< the neighbourhoods tried, the mesh's units
  std::vector<std::size_t> radius_counts;  ///< how many vertices settled on each
};

/** Moves each vertex of `mesh` along its normal onto the surface of the points around it: a weighted quadratic height
  * field fitted in the vertex's tangent frame to the points within a slab along its normal, on the largest
  * neighbourhood whose estimate is still consistent with the smaller ones (intersection of confidence intervals,
  * with the noise estimated from the fits' residuals). A field learned on a grid of one point spacing is trilinear
  * between its nodes and rounds what curves within a cell; its mesh is within a cell of the data but not on it.
  * Noise-free points get small neighbourhoods (no averaging needed: the curvature is kept), noisy ones large (the
  * noise averaged out), sharp edges and thin walls small again (larger ones disagree). The connectivity is kept, so
  * a closed mesh stays closed. Vertices without enough points around them, or at the edge of the data (the points'
  * centroid off to one side), are left where they are. Throws std::invalid_argument on fewer than 2 points, a
  * non-finite point, points that all coincide, or bad options; the mesh is then unchanged. */
MeshProjectionReport projectMeshOntoPoints (pcl::PolygonMesh &mesh, const PointMatrix &points,
                                            const MeshProjectionOptions &options = MeshProjectionOptions ());
} // namespace pcl_neural_sdf
