#include <pcl_neural_sdf/mesh/point_spread.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
namespace
{
constexpr std::size_t kMaxSamples = 1000000;
constexpr double kFarFactor = 1000;  // a bounding box this many core spans wide is not one object

std::string
number (double v)
{
  char buf[32];
  std::snprintf (buf, sizeof buf, "%.3g", v);
  return buf;
}
} // namespace

PointSpread
measurePointSpread (const float *xyz, std::size_t count, std::size_t stride)
{
  return measurePointSpread (count, [&] (const std::function<void (const float *)> &fn) {
    for (std::size_t i = 0; i < count; ++i)
      fn (xyz + i * stride);
  });
}

PointSpread
measurePointSpread (std::size_t count, const PointVisitor &visit)
{
  PointSpread s;
  s.points = count;
  if (count == 0)
    return s;
  const std::size_t step = std::max<std::size_t> (1, count / kMaxSamples);
  std::vector<Eigen::Vector3d> samples;
  std::size_t i = 0;
  visit ([&] (const float *p) {
    if (i++ % step == 0)
    {
      const Eigen::Vector3d q (p[0], p[1], p[2]);
      if (q.allFinite ())
        samples.push_back (q);
    }
  });
  if (samples.empty ())
  {
    s.non_finite = count;
    return s;
  }
  // Percentiles per axis.
  std::vector<double> axis (samples.size ());
  const std::size_t lo_rank = std::size_t (0.005 * double (samples.size () - 1));
  const std::size_t hi_rank = std::size_t (std::ceil (0.995 * double (samples.size () - 1)));
  for (int a = 0; a < 3; ++a)
  {
    for (std::size_t k = 0; k < samples.size (); ++k)
      axis[k] = samples[k][a];
    std::nth_element (axis.begin (), axis.begin () + std::ptrdiff_t (lo_rank), axis.end ());
    s.core_min[a] = axis[lo_rank];
    std::nth_element (axis.begin (), axis.begin () + std::ptrdiff_t (hi_rank), axis.end ());
    s.core_max[a] = axis[hi_rank];
  }
  // Principal axes of the core points (the far ones would turn them).
  Eigen::Vector3d mean = Eigen::Vector3d::Zero ();
  std::size_t core = 0;
  const auto inCore = [&] (const Eigen::Vector3d &p) {
    return (p.array () >= s.core_min.array ()).all () && (p.array () <= s.core_max.array ()).all ();
  };
  for (const Eigen::Vector3d &p : samples)
    if (inCore (p))
    {
      mean += p;
      ++core;
    }
  mean /= double (std::max<std::size_t> (core, 1));
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero ();
  for (const Eigen::Vector3d &p : samples)
    if (inCore (p))
      cov += (p - mean) * (p - mean).transpose ();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig (cov);
  const Eigen::Matrix3d axes = eig.eigenvectors ();  // ascending eigenvalues: column 2 is the longest axis
  // Every point: the box, the far ones, the extents along the axes.
  const double core_span = (s.core_max - s.core_min).maxCoeff ();
  const Eigen::Vector3d far_lo = s.core_min.array () - kFarFactor * core_span,
                        far_hi = s.core_max.array () + kFarFactor * core_span;
  s.box_min = Eigen::Vector3d::Constant (std::numeric_limits<double>::max ());
  s.box_max = -s.box_min;
  Eigen::Vector3d proj_min = s.box_min, proj_max = s.box_max;
  double largest = 0;
  visit ([&] (const float *xyz) {
    const Eigen::Vector3d p (xyz[0], xyz[1], xyz[2]);
    if (!p.allFinite ())
    {
      ++s.non_finite;
      return;
    }
    s.box_min = s.box_min.cwiseMin (p);
    s.box_max = s.box_max.cwiseMax (p);
    largest = std::max (largest, p.cwiseAbs ().maxCoeff ());
    if ((p.array () < far_lo.array ()).any () || (p.array () > far_hi.array ()).any ())
    {
      ++s.far_points;
      return;
    }
    const Eigen::Vector3d q = axes.transpose () * (p - mean);
    proj_min = proj_min.cwiseMin (q);
    proj_max = proj_max.cwiseMax (q);
  });
  const Eigen::Vector3d extent = proj_max - proj_min;
  s.principal_extent = Eigen::Vector3d (extent[2], extent[1], extent[0]);
  s.rounding = 8 * double (std::numeric_limits<float>::epsilon ()) * largest;
  return s;
}

void
checkPointsSpanAVolume (const PointSpread &s)
{
  if (s.points == 0)
    throw std::invalid_argument ("the point cloud is empty");
  if (s.non_finite > 0)
    throw std::invalid_argument ("the point cloud contains non-finite (NaN or Inf) coordinates (" +
                                 std::to_string (s.non_finite) + " of " + std::to_string (s.points) + " points)");
  const double core_span = (s.core_max - s.core_min).maxCoeff ();
  const double box_span = (s.box_max - s.box_min).maxCoeff ();  // of every finite point, the far ones included
  if (s.far_points > 0)
    throw std::invalid_argument (std::to_string (s.far_points) + " of " + std::to_string (s.points) +
                                 " points lie far outside the others (the box spans " + number (box_span) +
                                 ", its central 99 % " + number (core_span) +
                                 "): a sensor's no-return value or mixed units? Remove them (pcl::PassThrough, "
                                 "pcl::StatisticalOutlierRemoval)");
  const Eigen::Vector3d &e = s.principal_extent;
  const auto none = [&] (double extent) { return extent <= std::max (1e-5 * e[0], s.rounding); };
  if (!(e[0] > s.rounding))
    throw std::invalid_argument ("all " + std::to_string (s.points) + " points coincide (span " + number (e[0]) + ")");
  if (none (e[1]))
    throw std::invalid_argument ("the points lie on one line (width " + number (e[1]) + " over a length of " +
                                 number (e[0]) + "): no closed surface encloses them");
  if (none (e[2]))
    throw std::invalid_argument ("the points lie in one plane (thickness " + number (e[2]) + " over a span of " +
                                 number (e[0]) + "): no closed surface encloses them");
}
} // namespace pcl_neural_sdf
