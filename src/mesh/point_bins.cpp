#include "mesh/point_bins.h"

#include "mesh/point_index.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <omp.h>
#include <stdexcept>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
namespace
{
/** The two smallest of the squared distances offered, as a multiset (a duplicate of the query counts). */
struct TwoNearest
{
  float d0 = std::numeric_limits<float>::infinity (), d1 = std::numeric_limits<float>::infinity ();
  void offer (float d)
  {
    if (d < d0)
    {
      d1 = d0;
      d0 = d;
    }
    else if (d < d1)
      d1 = d;
  }
};

/** The median of the positive second-nearest distances of an evenly strided ≤ 65 536 of the points: the scale of
  * the bins (0 where they all coincide). */
float
sampleSpacing (const PointMatrix &cloud, Eigen::Index &sample_size, int threads)
{
  const Eigen::Index stride = std::max<Eigen::Index> (1, cloud.rows () >> 16);
  PointMatrix sample ((cloud.rows () + stride - 1) / stride, 3);
  for (Eigen::Index i = 0; i < sample.rows (); ++i)
    sample.row (i) = cloud.row (i * stride);
  sample_size = sample.rows ();
  if (sample.rows () < 2)
    return 0.f;
  std::vector<int> idx;
  std::vector<float> dist;
  PointIndex (sample).knn (sample, 2, idx, dist, threads);
  std::vector<float> second (std::size_t (sample.rows ()));
  for (Eigen::Index i = 0; i < sample.rows (); ++i)
    second[std::size_t (i)] = dist[std::size_t (2 * i + 1)];
  return medianOfPositive (std::move (second));
}
} // namespace

float
medianOfPositive (std::vector<float> values)
{
  values.erase (std::remove_if (values.begin (), values.end (), [] (float v) { return !(v > 0); }), values.end ());
  if (values.empty ())
    return 0.f;
  std::nth_element (values.begin (), values.begin () + std::ptrdiff_t (values.size () / 2), values.end ());
  return values[values.size () / 2];
}

Eigen::VectorXf
secondNearestDistances (const PointMatrix &cloud, const PointMatrix &queries, int threads)
{
  const Eigen::Index n = cloud.rows ();
  if (n < 2)
    throw std::invalid_argument ("second-nearest distances need at least 2 points");
  const int nt = threads > 0 ? threads : omp_get_num_procs ();
  Eigen::VectorXf out (queries.rows ());
  std::vector<Eigen::Index> by_tree;  // the queries the bins do not settle
  const auto answer_by_tree = [&] {
    if (by_tree.empty ())
      return;
    PointMatrix q (Eigen::Index (by_tree.size ()), 3);
    for (std::size_t i = 0; i < by_tree.size (); ++i)
      q.row (Eigen::Index (i)) = queries.row (by_tree[i]);
    std::vector<int> idx;
    std::vector<float> dist;
    PointIndex (cloud).knn (q, 2, idx, dist, nt);
    for (std::size_t i = 0; i < by_tree.size (); ++i)
      out[by_tree[i]] = dist[2 * i + 1];
  };

  // Bins of about two point spacings of a solid (the sample's spacing scaled by the density ratio as in 3-D), at
  // most two per point; a cloud that will not bin (all points on one spot, more than 2^32) goes to the tree whole.
  Eigen::Index sample_size = 0;
  const float sample_spacing = sampleSpacing (cloud, sample_size, nt);
  const Eigen::Array3d lo = cloud.colwise ().minCoeff ().transpose ().cast<double> ().array (),
                       hi = cloud.colwise ().maxCoeff ().transpose ().cast<double> ().array ();
  double h = 2.0 * double (sample_spacing) * std::cbrt (double (sample_size) / double (n));
  if (!(h > 0) || !std::isfinite (h) || n >= (Eigen::Index (1) << 32) - 1)
  {
    by_tree.resize (std::size_t (queries.rows ()));
    for (Eigen::Index i = 0; i < queries.rows (); ++i)
      by_tree[std::size_t (i)] = i;
    answer_by_tree ();
    return out;
  }
  double bins = 1;
  for (int a = 0; a < 3; ++a)
    bins *= std::floor ((hi[a] - lo[a]) / h) + 1;
  if (bins > 2.0 * double (n))
    h *= std::cbrt (bins / (2.0 * double (n))) * 1.001;
  int nb[3];
  for (int a = 0; a < 3; ++a)
    nb[a] = int (std::floor ((hi[a] - lo[a]) / h)) + 1;
  const std::size_t total = std::size_t (nb[0]) * std::size_t (nb[1]) * std::size_t (nb[2]);
  const auto coordinate = [&] (float x, int a) { return std::clamp (int (std::floor ((double (x) - lo[a]) / h)), 0, nb[a] - 1); };
  const auto binOf = [&] (const float *p) {
    return (std::size_t (coordinate (p[2], 2)) * std::size_t (nb[1]) + std::size_t (coordinate (p[1], 1))) * std::size_t (nb[0]) +
           std::size_t (coordinate (p[0], 0));
  };

  // The points sorted by bin (counting sort).
  const std::size_t count = std::size_t (n);
  std::vector<std::uint32_t> first (total + 1, 0), order (count), bin_of (count);
  for (Eigen::Index i = 0; i < n; ++i)
    ++first[(bin_of[std::size_t (i)] = std::uint32_t (binOf (cloud.row (i).data ()))) + 1];
  for (std::size_t b = 0; b < total; ++b)
    first[b + 1] += first[b];
  {
    std::vector<std::uint32_t> next (first.begin (), first.end () - 1);
    for (Eigen::Index i = 0; i < n; ++i)
      order[next[bin_of[std::size_t (i)]]++] = std::uint32_t (i);
  }
  std::vector<std::uint32_t> ().swap (bin_of);

  std::vector<std::vector<Eigen::Index>> unsettled (static_cast<std::size_t> (nt));
#pragma omp parallel num_threads(nt)
  {
    std::vector<Eigen::Index> &mine = unsettled[std::size_t (omp_get_thread_num ())];
#pragma omp for schedule(static)
    for (Eigen::Index qi = 0; qi < queries.rows (); ++qi)
    {
      const float *q = queries.row (qi).data ();
      bool in_box = true;
      for (int a = 0; a < 3; ++a)
        in_box = in_box && double (q[a]) >= lo[a] && double (q[a]) <= hi[a];
      bool settled = false;
      TwoNearest best;
      const int c[3] = {coordinate (q[0], 0), coordinate (q[1], 1), coordinate (q[2], 2)};
      for (int reach = 1; in_box && reach <= 3 && !settled; ++reach)
      {
        best = TwoNearest ();
        for (int k = std::max (0, c[2] - reach); k <= std::min (nb[2] - 1, c[2] + reach); ++k)
          for (int j = std::max (0, c[1] - reach); j <= std::min (nb[1] - 1, c[1] + reach); ++j)
          {
            const std::size_t row = (std::size_t (k) * std::size_t (nb[1]) + std::size_t (j)) * std::size_t (nb[0]);
            const std::size_t b0 = row + std::size_t (std::max (0, c[0] - reach)),
                              b1 = row + std::size_t (std::min (nb[0] - 1, c[0] + reach));
            for (std::uint32_t s = first[b0]; s < first[b1 + 1]; ++s)
            {
              const float *p = cloud.row (order[s]).data ();
              // FLANN's L2_Simple: differences query − point, squares summed in float, x then y then z.
              float d = 0, diff;
              diff = q[0] - p[0];
              d += diff * diff;
              diff = q[1] - p[1];
              d += diff * diff;
              diff = q[2] - p[2];
              d += diff * diff;
              best.offer (d);
            }
          }
        // Every point within reach·h of the query lies in these bins (a hundredth of a bin's margin for rounding).
        const double settle = (reach - 0.01) * h;
        settled = double (best.d1) < settle * settle;
      }
      if (settled)
        out[qi] = std::sqrt (best.d1);
      else
        mine.push_back (qi);
    }
  }
  for (const auto &u : unsettled)
    by_tree.insert (by_tree.end (), u.begin (), u.end ());
  answer_by_tree ();
  return out;
}
} // namespace detail
} // namespace pcl_neural_sdf
