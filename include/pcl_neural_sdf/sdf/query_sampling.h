#pragma once

#include <pcl_neural_sdf/sdf/sdf_options.h>
#include <pcl_neural_sdf/sdf/normalisation.h>

#include <cstdint>
#include <vector>

namespace pcl_neural_sdf
{
/** The training set of the pull loss: queries q and their nearest cloud point t, precomputed once. */
struct QuerySamples
{
  PointMatrix centres;       ///< the (possibly downsampled) cloud the queries are drawn around; targets come from it
  Eigen::VectorXf sigma;     ///< per centre: distance to its k-th neighbour
  PointMatrix queries;       ///< near queries first (queries_per_point per centre, centre-major), then uniform ones
  PointMatrix targets;       ///< nearest centre of each query
  float spacing = 0;         ///< the centres' median nearest-neighbour distance (duplicates skipped)
  std::size_t num_near = 0;
  std::size_t num_uniform = 0;
};

/** Query sampling of the reference code, with FLANN kd-trees through PCL for σ and the targets.
  * Works in normalised coordinates. Deterministic for a given seed. */
class QuerySampler
{
public:
  explicit QuerySampler (const SdfOptions &options = SdfOptions ()) : options_ (options) {}

  void setOptions (const SdfOptions &options) { options_ = options; }
  const SdfOptions &getOptions () const { return options_; }

  /** Throws std::invalid_argument when the cloud has no more than knn_k points. */
  QuerySamples sample (const PointMatrix &normalised_points, std::uint64_t seed) const;

  /** The downsampling step alone: the cloud itself when at most downsample_limit points. */
  PointMatrix downsample (const PointMatrix &points, std::uint64_t seed) const;

  /** The uniform lattice: inner_lattice³ points on [-0.5,0.5]³ followed by outer_lattice³ on [-1,1]³. */
  PointMatrix lattice () const;

private:
  SdfOptions options_;
};

/** Indices of m farthest-point samples of `points` (first index drawn from the seed). O(N·m).
  * `threads` = 0 uses all cores; the result does not depend on it. */
std::vector<int> farthestPointSampling (const PointMatrix &points, int m, std::uint64_t seed, int threads = 0);

/** For each query, the index of its nearest point in `cloud` (FLANN kd-tree). */
std::vector<int> nearestNeighbours (const PointMatrix &cloud, const PointMatrix &queries, int threads = 0);

/** For each point of `cloud`, the distance to its k-th nearest other point. With `spacing`, also the cloud's median
  * nearest-neighbour distance from the same search: per point the nearest of its k neighbours not on it (duplicates
  * skipped), 0 when there is none. */
Eigen::VectorXf kthNeighbourDistance (const PointMatrix &cloud, int k, int threads = 0, float *spacing = nullptr);
/** The same for `of`, points of `cloud` (each finds itself first): a large cloud's spacing from a sample of it. */
Eigen::VectorXf kthNeighbourDistance (const PointMatrix &cloud, const PointMatrix &of, int k, int threads = 0,
                                      float *spacing = nullptr);

/** The points of a cloud on its boundary (boundaryPoints). */
struct CloudBoundary
{
  std::vector<int> index;  ///< ascending
  /** Per boundary point: the unit direction away from its neighbours' centroid (outward), or 0 where the neighbourhood
    * is flat (a surface cloud's point: no side is known). */
  PointMatrix outward;
  float spacing = 0;       ///< the cloud's median nearest-neighbour distance
};

/** The points of `cloud` on its boundary, judged from each point's k nearest others: a point whose neighbours'
  * centroid lies more than a fifth of the k-th neighbour distance from it (a voxel of a solid's outer layer: its
  * neighbourhood is cut by the surface; a solid's interior point has a symmetric one), or whose neighbourhood is flat
  * (smallest covariance eigenvalue below 5 % of the largest: a point of a surface cloud). Deterministic; the result
  * does not depend on `threads`. Throws std::invalid_argument when the cloud has no more than k points or k < 3. */
CloudBoundary boundaryPoints (const PointMatrix &cloud, int k, int threads = 0);

} // namespace pcl_neural_sdf
