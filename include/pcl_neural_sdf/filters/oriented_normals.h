#pragma once

#include <pcl_neural_sdf/mesh/point_matrix.h>

#include <vector>

namespace pcl_neural_sdf
{
/** Unit normals for a cloud of surface points that has none, turned to agree with each other.
  *
  * Each point's normal is the direction of least spread of its nearest neighbours (itself included: PCA of their
  * covariance), at the scale of least surface variation among the nearest k, 3k/4 and k/2 (a smaller one where it
  * cuts the variation to under a quarter: the far face of a thin plate, or a crease, within reach of k). Their signs
  * are then made consistent by walking a minimum spanning tree of the k-neighbour graph, edges weighted
  * 1 − |n_i·n_j| (Hoppe et al., SIGGRAPH 1992), so a sign is passed on across flat parts first and never decided at a
  * crease. No sign passes to a neighbour far off either point's tangent plane (more than 55°: the
  * far face of a thin plate, across its edge), so each sheet of such a part is a piece of its own; each piece starts at
  * its point farthest from the cloud's centroid, whose normal is turned away from the centroid, and a piece smaller
  * than k points (a noisy point cut off) takes the sign its neighbours vote for. On a closed surface the result points
  * out of the object; on an open scan the two sides are a convention (away from the centroid at its outermost point).
  *
  * What pcl::NormalEstimation gives, plus the orientation it lacks (it turns every normal towards one viewpoint,
  * which flips them on any surface that is not seen whole from that point); the neighbours come from one batched
  * FLANN search, ~3× faster than PCL's per-point wrapper.
  *
  * `spread`, where given, gets each point's standard deviation of its neighbours along its normal (their noise, with
  * the curvature's share). Throws std::invalid_argument where k < 3 or there are fewer than k points. `threads` = 0:
  * all cores. */
PointMatrix estimateOrientedNormals (const PointMatrix &points, int k = 20, int threads = 0,
                                     std::vector<float> *spread = nullptr);
} // namespace pcl_neural_sdf
