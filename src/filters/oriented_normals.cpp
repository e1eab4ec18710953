#include <pcl_neural_sdf/filters/oriented_normals.h>

#include "mesh/point_index.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

namespace pcl_neural_sdf
{
namespace
{
/** |cos| of the angle between a neighbour's direction and a point's normal above which the neighbour is taken to lie
  * on another sheet (55°). */
constexpr float kOffPlane = 0.57f;

/** The PCA normal of every point from its nearest neighbours (rows of `idx`, k each, nearest first), at the scale
  * of least surface variation λ0 / (λ0 + λ1 + λ2) among the nearest k, 3k/4 and k/2 (Pauly et al. 2002), a smaller
  * one taken only where its variation is under a quarter of the larger's: noise alone favours the most neighbours
  * (fewer give about twice the variation, and a noisier normal; a margin of one half still cost the one-sided scans at
  * 0.5 mm of noise 2–6 %), a second sheet within reach (the far face of a thin plate) or a crease gives many times
  * more. `spread` gets each point's standard deviation along its normal, √λ0, at the scale taken. */
PointMatrix
pcaNormals (const PointMatrix &points, const std::vector<int> &idx, int k, std::vector<float> *spread)
{
  const Eigen::Index n = points.rows ();
  const int scales[3] = {std::max (3, (k + 1) / 2), std::max (3, (3 * k + 3) / 4), k};
  PointMatrix normals (n, 3);
  if (spread)
    spread->assign (std::size_t (n), 0.f);
  for (Eigen::Index i = 0; i < n; ++i)
  {
    // Moments about the point itself, so that the sums stay well conditioned far from the origin.
    const Eigen::Vector3d origin = points.row (i).transpose ().cast<double> ();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero ();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero ();
    double variation[3], least[3];
    Eigen::Vector3d normal[3];
    for (int j = 0, s = 0; j < k; ++j)
    {
      const Eigen::Vector3d d = points.row (idx[std::size_t (i) * k + j]).transpose ().cast<double> () - origin;
      sum += d;
      outer += d * d.transpose ();
      for (; s < 3 && scales[s] == j + 1; ++s)
      {
        const double m = double (j + 1);
        const Eigen::Matrix3d cov = outer / m - (sum / m) * (sum / m).transpose ();
        // Eigenvalues ascending: the first eigenvector is the direction of least spread.
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig (cov);
        const double total = eig.eigenvalues ().sum ();
        variation[s] = total > 0 ? eig.eigenvalues ()[0] / total : 0.0;
        least[s] = std::max (0.0, eig.eigenvalues ()[0]);
        normal[s] = eig.eigenvectors ().col (0);
      }
    }
    int best = 2;
    for (int s = 1; s >= 0; --s)
      if (variation[s] < 0.25 * variation[best])
        best = s;
    normals.row (i) = normal[best].cast<float> ().transpose ();
    if (spread)
      (*spread)[std::size_t (i)] = float (std::sqrt (least[best]));
  }
  return normals;
}
} // namespace

PointMatrix
estimateOrientedNormals (const PointMatrix &points, int k, int threads, std::vector<float> *spread)
{
  const Eigen::Index n = points.rows ();
  if (k < 3)
    throw std::invalid_argument ("normal estimation needs at least 3 neighbours per point (k = " + std::to_string (k) + ")");
  if (n < k)
    throw std::invalid_argument ("normal estimation with " + std::to_string (k) + " neighbours needs at least as many points (" +
                                 std::to_string (n) + " given)");
  std::vector<int> idx;
  std::vector<float> dist;
  detail::PointIndex (points).knn (points, k, idx, dist, threads);
  PointMatrix normals = pcaNormals (points, idx, k, spread);

  // Prim's minimum spanning tree over the k-neighbour graph (made symmetric: an edge is usable from either end), one
  // piece of the graph at a time, each started at its outermost point; a normal is flipped to agree with the one it
  // is reached from.
  std::vector<std::vector<int>> reverse (static_cast<std::size_t> (n));
  for (Eigen::Index i = 0; i < n; ++i)
    for (int j = 0; j < k; ++j)
      if (idx[std::size_t (i) * k + j] != int (i))
        reverse[std::size_t (idx[std::size_t (i) * k + j])].push_back (int (i));
  const Eigen::RowVector3f centroid = points.colwise ().mean ();
  std::vector<int> order (static_cast<std::size_t> (n));
  for (Eigen::Index i = 0; i < n; ++i)
    order[std::size_t (i)] = int (i);
  const Eigen::VectorXf radius = (points.rowwise () - centroid).rowwise ().norm ();
  std::sort (order.begin (), order.end (), [&] (int a, int b) { return radius[a] > radius[b] || (radius[a] == radius[b] && a < b); });

  std::vector<char> done (static_cast<std::size_t> (n), 0);
  using Edge = std::tuple<float, int, int>;  // weight, from, to
  std::priority_queue<Edge, std::vector<Edge>, std::greater<Edge>> queue;
  const auto push_edges = [&] (int i) {
    const auto push = [&] (int j) {
      if (done[std::size_t (j)])
        return;
      // A neighbour far off either point's tangent plane is on another sheet (the far face of a thin plate, across
      // its edge): no sign passes that way; each sheet then gets its own start.
      const Eigen::RowVector3f chord = (points.row (j) - points.row (i)).normalized ();
      if (std::fabs (chord.dot (normals.row (i))) > kOffPlane || std::fabs (chord.dot (normals.row (j))) > kOffPlane)
        return;
      queue.emplace (1.0f - std::fabs (normals.row (i).dot (normals.row (j))), i, j);
    };
    for (int j = 0; j < k; ++j)
      push (idx[std::size_t (i) * k + j]);
    for (int j : reverse[std::size_t (i)])
      push (j);
  };
  std::vector<int> piece (static_cast<std::size_t> (n), -1);
  std::vector<std::size_t> piece_size;
  for (int seed : order)
  {
    if (done[std::size_t (seed)])
      continue;
    const int id = int (piece_size.size ());
    piece_size.push_back (0);
    if (normals.row (seed).dot (points.row (seed) - centroid) < 0)
      normals.row (seed) *= -1.0f;
    done[std::size_t (seed)] = 1;
    piece[std::size_t (seed)] = id;
    ++piece_size.back ();
    push_edges (seed);
    while (!queue.empty ())
    {
      const auto [w, from, to] = queue.top ();
      queue.pop ();
      if (done[std::size_t (to)])
        continue;
      if (normals.row (from).dot (normals.row (to)) < 0)
        normals.row (to) *= -1.0f;
      done[std::size_t (to)] = 1;
      piece[std::size_t (to)] = id;
      ++piece_size.back ();
      push_edges (to);
    }
  }
  // A piece smaller than a neighbourhood is not a sheet but a noisy point or two cut off by the off-plane rule: it
  // takes the sign its neighbours in larger pieces vote for.
  std::vector<double> vote (piece_size.size (), 0.0);
  for (Eigen::Index i = 0; i < n; ++i)
    if (piece_size[std::size_t (piece[std::size_t (i)])] < std::size_t (k))
      for (int j = 0; j < k; ++j)
      {
        const int o = idx[std::size_t (i) * k + j];
        if (piece_size[std::size_t (piece[std::size_t (o)])] >= std::size_t (k))
          vote[std::size_t (piece[std::size_t (i)])] += normals.row (i).dot (normals.row (o));
      }
  for (Eigen::Index i = 0; i < n; ++i)
    if (vote[std::size_t (piece[std::size_t (i)])] < 0)
      normals.row (i) *= -1.0f;
  return normals;
}
} // namespace pcl_neural_sdf
