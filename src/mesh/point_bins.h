// Internal: nearest-neighbour distances of a large cloud from a uniform grid of bins, the same floats as the FLANN
// kd-tree's (PointIndex). For the grid learner's point spacing: a 240 mm bone's 7.7 M voxel centres took 2.1 s to
// index and search with the kd-tree (its build is one thread), 0.4 s binned.
#pragma once

#include <pcl_neural_sdf/mesh/point_matrix.h>

#include <Eigen/Core>

#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
/** For every row of `queries`, the distance to its second-nearest point of `cloud` (the nearest being the query itself
  * where it is one of the cloud's points): PointIndex (cloud).knn (queries, 2, …)'s second distance, the same float
  * (the squared distance summed over x, y, z in float, as FLANN's L2_Simple; its square root). A query whose two
  * nearest the bins within 3 of its own do not settle (an outlier) is answered by the kd-tree. `threads` 0: all
  * cores. Needs at least 2 points. */
Eigen::VectorXf secondNearestDistances (const PointMatrix &cloud, const PointMatrix &queries, int threads = 0);

/** The median of the positive values (the upper one of an even count; 0 where none is): a cloud's point spacing from
  * its nearest-neighbour distances, a point's duplicates (distance 0) left out. */
float medianOfPositive (std::vector<float> values);
} // namespace detail
} // namespace pcl_neural_sdf
