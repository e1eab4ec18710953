// Internal: an exact kd-tree over a PointMatrix, built once, searched in batch. The sampling (query targets,
// neighbour spreads) and the evaluation (surface-to-surface distances) both use it. FLANN's own batch search,
// not pcl::KdTreeFLANN: PCL's per-point wrapper costs ~3x more per query (10^6 x 10^6 points: 5.5 us a query).
#pragma once

#include <pcl_neural_sdf/mesh/point_matrix.h>

#include <flann/flann.hpp>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
class PointIndex
{
public:
  /** `points` must outlive the index (FLANN keeps a view, no copy). */
  explicit PointIndex (const PointMatrix &points)
    : data_ (const_cast<float *> (points.data ()), points.rows (), 3), index_ (data_, flann::KDTreeSingleIndexParams (15))
  {
    if (points.rows () == 0)
      throw std::invalid_argument ("nearest neighbours in an empty cloud");
    index_.buildIndex ();
  }

  /** The k nearest points of each query (ascending; exact: unlimited checks, eps 0), row-major n x k, as indices and
    * Euclidean distances. `threads` = 0: all cores. */
  void knn (const PointMatrix &queries, int k, std::vector<int> &idx, std::vector<float> &dist, int threads = 0) const
  {
    idx.resize (std::size_t (queries.rows ()) * k);
    dist.resize (idx.size ());
    if (queries.rows () == 0)
      return;
    flann::Matrix<float> q (const_cast<float *> (queries.data ()), queries.rows (), 3);
    flann::Matrix<int> mi (idx.data (), queries.rows (), k);
    flann::Matrix<float> md (dist.data (), queries.rows (), k);
    flann::SearchParams params (flann::FLANN_CHECKS_UNLIMITED, 0.0f, k > 1);
    params.cores = threads;  // FLANN: 0 = all cores
    index_.knnSearch (q, mi, md, k, params);
    for (auto &d : dist)
      d = std::sqrt (d);
  }

  /** Index of the nearest point of each query; its distance too when `dist` is given. */
  std::vector<int> nearest (const PointMatrix &queries, std::vector<float> *dist = nullptr, int threads = 0) const
  {
    std::vector<int> idx;
    std::vector<float> d;
    knn (queries, 1, idx, d, threads);
    if (dist)
      *dist = std::move (d);
    return idx;
  }

private:
  flann::Matrix<float> data_;
  mutable flann::Index<flann::L2_Simple<float>> index_;  // knnSearch is not const in FLANN's API
};
} // namespace detail
} // namespace pcl_neural_sdf
