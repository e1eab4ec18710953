#include <pcl_neural_sdf/evaluation/gaussian_curvature.h>
#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/mesh/weld.h>

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
/** On a welded mesh: duplicate vertices would read as boundary (π − Σθ) and break Gauss–Bonnet. */
GaussianCurvature
curvatureOfWelded (const TriangleMesh &mesh)
{
  const pcl::PointCloud<pcl::PointXYZ> &v = mesh.vertices;
  const std::size_t n = v.size ();
  GaussianCurvature g;
  Eigen::VectorXd angle_sum = Eigen::VectorXd::Zero (n);
  g.mixed_area = Eigen::VectorXd::Zero (n);
  std::map<std::pair<int, int>, int> edge_use;
  std::vector<char> used (n, 0);
  for (const auto &f : mesh.faces)
  {
    const int id[3] = {int (f[0]), int (f[1]), int (f[2])};
    Eigen::Vector3d p[3];
    for (int c = 0; c < 3; ++c)
    {
      p[c] = v[id[c]].getVector3fMap ().cast<double> ();
      used[id[c]] = 1;
      ++edge_use[{std::min (id[c], id[(c + 1) % 3]), std::max (id[c], id[(c + 1) % 3])}];
    }
    const double area = 0.5 * (p[1] - p[0]).cross (p[2] - p[0]).norm ();
    // Angles of every triangle count, slivers included (0, 0 and π): dropping them breaks Gauss–Bonnet.
    double ang[3];
    for (int c = 0; c < 3; ++c)
    {
      const Eigen::Vector3d a = p[(c + 1) % 3] - p[c], b = p[(c + 2) % 3] - p[c];
      ang[c] = std::atan2 (a.cross (b).norm (), a.dot (b));
      angle_sum[id[c]] += ang[c];
    }
    if (!(area > 0))
      continue;
    // Mixed Voronoi area: the Voronoi region for non-obtuse triangles, else area/2 at the obtuse corner, area/4 elsewhere.
    const bool obtuse = ang[0] > M_PI / 2 || ang[1] > M_PI / 2 || ang[2] > M_PI / 2;
    for (int c = 0; c < 3; ++c)
    {
      if (obtuse)
        g.mixed_area[id[c]] += ang[c] > M_PI / 2 ? area / 2 : area / 4;
      else
      {
        const int i1 = (c + 1) % 3, i2 = (c + 2) % 3;
        const double cot1 = 1.0 / std::tan (ang[i1]), cot2 = 1.0 / std::tan (ang[i2]);
        g.mixed_area[id[c]] += ((p[c] - p[i2]).squaredNorm () * cot1 + (p[c] - p[i1]).squaredNorm () * cot2) / 8.0;
      }
    }
  }
  std::vector<char> boundary (n, 0);
  for (const auto &e : edge_use)
    if (e.second == 1)
      boundary[e.first.first] = boundary[e.first.second] = 1;
  g.angle_deficit = Eigen::VectorXd::Zero (n);
  g.curvature = Eigen::VectorXd::Zero (n);
  for (std::size_t i = 0; i < n; ++i)
  {
    if (!used[i])
      continue;
    g.angle_deficit[i] = (boundary[i] ? M_PI : 2 * M_PI) - angle_sum[i];
    g.curvature[i] = g.mixed_area[i] > 0 ? g.angle_deficit[i] / g.mixed_area[i] : 0.0;
  }
  g.total_deficit = g.angle_deficit.sum ();
  g.vertices = mesh.vertices;
  return g;
}
} // namespace

GaussianCurvature
computeGaussianCurvature (const pcl::PolygonMesh &input)
{
  return curvatureOfWelded (weldMesh (TriangleMesh::fromPolygonMesh (input)));
}

DistributionSummary
summarise (const Eigen::VectorXd &values, int kde_points)
{
  DistributionSummary s;
  if (values.size () == 0)
    return s;
  std::vector<double> v (values.data (), values.data () + values.size ());
  std::sort (v.begin (), v.end ());
  auto q = [&] (double p) {
    const double pos = p * (v.size () - 1);
    const std::size_t lo = std::size_t (std::floor (pos));
    const std::size_t hi = std::min (v.size () - 1, lo + 1);
    return v[lo] + (pos - lo) * (v[hi] - v[lo]);
  };
  s.mean = values.mean ();
  s.median = q (0.5);
  s.q1 = q (0.25);
  s.q3 = q (0.75);
  s.iqr = s.q3 - s.q1;
  double var = 0;
  for (double x : v)
    var += (x - s.mean) * (x - s.mean);
  const double sd = v.size () > 1 ? std::sqrt (var / (v.size () - 1)) : 0.0;
  // Silverman's rule of thumb; robust to heavy tails through the IQR.
  double h = 0.9 * std::min (sd, s.iqr / 1.34) * std::pow (double (v.size ()), -0.2);
  if (!(h > 0))
    h = sd > 0 ? sd * 0.1 : 1e-6;
  const double lo = q (0.01) - 3 * h, hi = q (0.99) + 3 * h;
  s.kde_x.resize (kde_points);
  s.kde_density.assign (kde_points, 0.0);
  const double norm = 1.0 / (v.size () * h * std::sqrt (2 * M_PI));
  for (int k = 0; k < kde_points; ++k)
  {
    const double x = lo + (hi - lo) * k / std::max (1, kde_points - 1);
    s.kde_x[k] = x;
    // Only samples within 5 h contribute noticeably; v is sorted.
    auto a = std::lower_bound (v.begin (), v.end (), x - 5 * h), b = std::upper_bound (v.begin (), v.end (), x + 5 * h);
    double acc = 0;
    for (auto it = a; it != b; ++it)
    {
      const double u = (x - *it) / h;
      acc += std::exp (-0.5 * u * u);
    }
    s.kde_density[k] = acc * norm;
  }
  return s;
}

std::vector<Eigen::VectorXd>
ballCurvature (const pcl::PolygonMesh &input, const std::vector<double> &radii)
{
  const TriangleMesh mesh = weldMesh (TriangleMesh::fromPolygonMesh (input));
  const GaussianCurvature g = curvatureOfWelded (mesh);
  pcl::PointCloud<pcl::PointXYZ>::Ptr v (new pcl::PointCloud<pcl::PointXYZ> (mesh.vertices));
  Eigen::Vector3f lo = Eigen::Vector3f::Constant (1e30f), hi = Eigen::Vector3f::Constant (-1e30f);
  for (const auto &p : *v)
  {
    lo = lo.cwiseMin (p.getVector3fMap ());
    hi = hi.cwiseMax (p.getVector3fMap ());
  }
  const float scale = 1.0f / std::max (1e-12f, (hi - lo).maxCoeff ());
  for (auto &p : *v)
    p.getVector3fMap () = (p.getVector3fMap () - lo) * scale;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud (v);
  std::vector<Eigen::VectorXd> out;
  for (double r : radii)
  {
    if (!(r > 0))
      throw std::invalid_argument ("curvature radii must be > 0");
    Eigen::VectorXd k (v->size ());
#pragma omp parallel
    {
      pcl::Indices idx;
      std::vector<float> d2;
#pragma omp for schedule(dynamic, 256)
      for (std::size_t i = 0; i < v->size (); ++i)
      {
        tree.radiusSearch ((*v)[i], r, idx, d2);
        double s = 0;
        for (auto j : idx)
          s += g.angle_deficit[j];
        k[i] = s / (M_PI * r * r);
      }
    }
    out.push_back (k);
  }
  return out;
}
} // namespace pcl_neural_sdf
