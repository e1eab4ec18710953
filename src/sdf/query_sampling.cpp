#include <pcl_neural_sdf/sdf/query_sampling.h>

#include "mesh/point_bins.h"
#include "mesh/point_index.h"

#include <Eigen/Eigenvalues>
#include <omp.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

namespace pcl_neural_sdf
{
namespace
{
int
threadCount (int threads)
{
  return threads > 0 ? threads : omp_get_num_procs ();
}
} // namespace

std::vector<int>
farthestPointSampling (const PointMatrix &points, int m, std::uint64_t seed, int threads)
{
  const Eigen::Index n = points.rows ();
  if (n == 0 || m <= 0)
    return {};
  m = static_cast<int> (std::min<Eigen::Index> (m, n));
  std::vector<int> picked;
  picked.reserve (m);
  std::vector<float> dist (n, std::numeric_limits<float>::max ());
  std::mt19937_64 rng (seed);
  int current = static_cast<int> (std::uniform_int_distribution<Eigen::Index> (0, n - 1) (rng));
  for (int s = 0; s < m; ++s)
  {
    picked.push_back (current);
    const Eigen::RowVector3f c = points.row (current);
    float best = -1.f;
    int best_i = 0;
#pragma omp parallel num_threads(threadCount (threads))
    {
      float tbest = -1.f;
      int tbest_i = 0;
#pragma omp for nowait
      for (Eigen::Index i = 0; i < n; ++i)
      {
        const float d = (points.row (i) - c).squaredNorm ();
        if (d < dist[i])
          dist[i] = d;
        if (dist[i] > tbest || (dist[i] == tbest && i < tbest_i))
        {
          tbest = dist[i];
          tbest_i = static_cast<int> (i);
        }
      }
#pragma omp critical
      {
        // Ties broken by the lower index so the result does not depend on the thread count.
        if (tbest > best || (tbest == best && tbest_i < best_i))
        {
          best = tbest;
          best_i = tbest_i;
        }
      }
    }
    current = best_i;
  }
  return picked;
}

std::vector<int>
nearestNeighbours (const PointMatrix &cloud, const PointMatrix &queries, int threads)
{
  if (queries.rows () == 0)
    return {};
  return detail::PointIndex (cloud).nearest (queries, nullptr, threadCount (threads));
}

Eigen::VectorXf
kthNeighbourDistance (const PointMatrix &cloud, int k, int threads, float *spacing)
{
  return kthNeighbourDistance (cloud, cloud, k, threads, spacing);
}

Eigen::VectorXf
kthNeighbourDistance (const PointMatrix &cloud, const PointMatrix &of, int k, int threads, float *spacing)
{
  if (cloud.rows () <= k)
    throw std::invalid_argument ("the point cloud has " + std::to_string (cloud.rows ()) + " points, fewer than k+1 = " +
                                 std::to_string (k + 1) + " needed for the k-th neighbour distance");
  // k+1 neighbours including the point itself (the reference queries 51 for k = 50).
  std::vector<int> idx;
  std::vector<float> dist;
  detail::PointIndex (cloud).knn (of, k + 1, idx, dist, threadCount (threads));
  Eigen::VectorXf out (of.rows ());
  for (Eigen::Index i = 0; i < of.rows (); ++i)
    out[i] = dist[std::size_t (i) * (k + 1) + k];
  if (spacing)
  {
    std::vector<float> positive;
    positive.reserve (std::size_t (of.rows ()));
    for (Eigen::Index i = 0; i < of.rows (); ++i)
      for (int j = 1; j <= k; ++j)  // the first neighbour not on the point (0: itself)
        if (dist[std::size_t (i) * (k + 1) + j] > 0)
        {
          positive.push_back (dist[std::size_t (i) * (k + 1) + j]);
          break;
        }
    *spacing = detail::medianOfPositive (std::move (positive));
  }
  return out;
}

CloudBoundary
boundaryPoints (const PointMatrix &cloud, int k, int threads)
{
  if (cloud.rows () <= k || k < 3)
    throw std::invalid_argument ("boundary points need more than k = " + std::to_string (k) + " >= 3 points; the cloud has " +
                                 std::to_string (cloud.rows ()));
  std::vector<int> idx;
  std::vector<float> dist;
  detail::PointIndex (cloud).knn (cloud, k + 1, idx, dist, threadCount (threads));
  const Eigen::Index n = cloud.rows ();
  std::vector<char> flag (n, 0);
  PointMatrix outward = PointMatrix::Zero (n, 3);
  std::vector<float> nearest (n);
#pragma omp parallel for num_threads(threadCount (threads))
  for (Eigen::Index i = 0; i < n; ++i)
  {
    const int *nb = &idx[std::size_t (i) * (k + 1)];
    nearest[i] = dist[std::size_t (i) * (k + 1) + 1];
    Eigen::Vector3d mean = Eigen::Vector3d::Zero ();
    for (int j = 1; j <= k; ++j)  // neighbour 0 is the point itself
      mean += cloud.row (nb[j]).cast<double> ().transpose ();
    mean /= k;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero ();
    for (int j = 1; j <= k; ++j)
    {
      const Eigen::Vector3d d = cloud.row (nb[j]).cast<double> ().transpose () - mean;
      cov += d * d.transpose ();
    }
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> (cov, Eigen::EigenvaluesOnly).eigenvalues ();
    const Eigen::Vector3d away = cloud.row (i).cast<double> ().transpose () - mean;
    const bool cut = away.norm () > 0.2 * dist[std::size_t (i) * (k + 1) + k], flat = ev[0] < 0.05 * ev[2];
    flag[i] = cut || flat;
    if (cut && !flat)
      outward.row (i) = away.normalized ().cast<float> ().transpose ();
  }
  CloudBoundary out;
  for (Eigen::Index i = 0; i < n; ++i)
    if (flag[i])
      out.index.push_back (static_cast<int> (i));
  out.outward.resize (out.index.size (), 3);
  for (std::size_t j = 0; j < out.index.size (); ++j)
    out.outward.row (j) = outward.row (out.index[j]);
  std::nth_element (nearest.begin (), nearest.begin () + n / 2, nearest.end ());
  out.spacing = nearest[n / 2];
  return out;
}

PointMatrix
QuerySampler::lattice () const
{
  const int a = options_.sampling.inner_lattice, b = options_.sampling.outer_lattice;
  const std::size_t na = a >= 2 ? std::size_t (a) * a * a : 0, nb = b >= 2 ? std::size_t (b) * b * b : 0;
  PointMatrix out (na + nb, 3);
  std::size_t r = 0;
  auto fill = [&] (int n, float lo, float hi) {
    if (n < 2)
      return;
    const float step = (hi - lo) / float (n - 1);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k, ++r)
          out.row (r) << lo + i * step, lo + j * step, lo + k * step;
  };
  fill (a, -0.5f, 0.5f);
  fill (b, -1.f, 1.f);
  return out;
}

PointMatrix
QuerySampler::downsample (const PointMatrix &points, std::uint64_t seed) const
{
  if (static_cast<std::size_t> (points.rows ()) <= options_.sampling.downsample_limit)
    return points;
  std::vector<int> idx;
  if (options_.sampling.downsample_method == DownsampleMethod::FarthestPoint)
  {
    // The reference concatenates independent farthest-point samples of several sizes (5000 and 15000).
    for (std::size_t s = 0; s < options_.sampling.fps_sizes.size (); ++s)
    {
      const auto part = farthestPointSampling (points, options_.sampling.fps_sizes[s], seed + 7919 * (s + 1), options_.threads);
      idx.insert (idx.end (), part.begin (), part.end ());
    }
  }
  else
  {
    const std::size_t m = std::min<std::size_t> (
        std::accumulate (options_.sampling.fps_sizes.begin (), options_.sampling.fps_sizes.end (), std::size_t (0)), points.rows ());
    std::vector<int> all (points.rows ());
    std::iota (all.begin (), all.end (), 0);
    std::mt19937_64 rng (seed);
    std::shuffle (all.begin (), all.end (), rng);
    idx.assign (all.begin (), all.begin () + m);
  }
  return points (idx, Eigen::all);
}

QuerySamples
QuerySampler::sample (const PointMatrix &normalised_points, std::uint64_t seed) const
{
  QuerySamples s;
  s.centres = downsample (normalised_points, seed);
  s.sigma = kthNeighbourDistance (s.centres, options_.sampling.knn_k, options_.threads, &s.spacing);

  const std::size_t n = s.centres.rows (), qpp = options_.sampling.queries_per_point;
  s.num_near = n * qpp;
  const PointMatrix grid = options_.sampling.uniform_queries > 0 ? lattice () : PointMatrix (0, 3);
  s.num_uniform = std::min<std::size_t> (options_.sampling.uniform_queries, grid.rows ());
  s.queries.resize (s.num_near + s.num_uniform, 3);

  std::mt19937_64 rng (seed ^ 0x9E3779B97F4A7C15ull);
  std::normal_distribution<float> gauss (0.f, 1.f);
  const float scale = static_cast<float> (options_.sampling.sigma_scale);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < qpp; ++j)
    {
      const float sd = scale * s.sigma[i];
      const float dx = gauss (rng), dy = gauss (rng), dz = gauss (rng);
      s.queries.row (i * qpp + j) << s.centres (i, 0) + sd * dx, s.centres (i, 1) + sd * dy, s.centres (i, 2) + sd * dz;
    }
  if (s.num_uniform > 0)
  {
    // A random subset without replacement of the lattice union (partial Fisher-Yates).
    std::vector<int> all (grid.rows ());
    std::iota (all.begin (), all.end (), 0);
    for (std::size_t i = 0; i < s.num_uniform; ++i)
    {
      const std::size_t j = std::uniform_int_distribution<std::size_t> (i, all.size () - 1) (rng);
      std::swap (all[i], all[j]);
      s.queries.row (s.num_near + i) = grid.row (all[i]);
    }
  }
  s.targets = s.centres (nearestNeighbours (s.centres, s.queries, options_.threads), Eigen::all);
  return s;
}

} // namespace pcl_neural_sdf
