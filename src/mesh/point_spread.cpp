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
  // The visitor's passes without a std::function call a point (a 240 mm bone's 7.7 M voxels: 0.3 s of calls).
  const std::size_t step = PointSpreadMeasure::sampleStep (count);
  std::vector<Eigen::Vector3d> samples;
  for (std::size_t i = 0; i < count; i += step)
    PointSpreadMeasure::sample (samples, xyz + i * stride);
  const bool none = samples.empty ();
  PointSpreadMeasure m (count, std::move (samples));
  if (!none)
    for (std::size_t i = 0; i < count; ++i)
      m.add (xyz + i * stride);
  return m.result ();
}

std::size_t
PointSpreadMeasure::sampleStep (std::size_t count)
{
  return std::max<std::size_t> (1, count / kMaxSamples);
}

void
PointSpreadMeasure::sample (std::vector<Eigen::Vector3d> &samples, const float *xyz)
{
  const Eigen::Vector3d q (xyz[0], xyz[1], xyz[2]);
  if (q.allFinite ())
    samples.push_back (q);
}

PointSpreadMeasure::PointSpreadMeasure (std::size_t count, std::vector<Eigen::Vector3d> samples)
{
  PointSpread &s = s_;
  s.points = count;
  if (count == 0)
    return;
  if (samples.empty ())
  {
    s.non_finite = count;
    return;
  }
  empty_ = false;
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
  std::size_t core = 0;
  const auto inCore = [&] (const Eigen::Vector3d &p) {
    return (p.array () >= s.core_min.array ()).all () && (p.array () <= s.core_max.array ()).all ();
  };
  for (const Eigen::Vector3d &p : samples)
    if (inCore (p))
    {
      mean_ += p;
      ++core;
    }
  mean_ /= double (std::max<std::size_t> (core, 1));
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero ();
  for (const Eigen::Vector3d &p : samples)
    if (inCore (p))
      cov += (p - mean_) * (p - mean_).transpose ();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig (cov);
  axes_ = eig.eigenvectors ();  // ascending eigenvalues: column 2 is the longest axis
  const double core_span = (s.core_max - s.core_min).maxCoeff ();
  far_lo_ = s.core_min.array () - kFarFactor * core_span;
  far_hi_ = s.core_max.array () + kFarFactor * core_span;
  s.box_min = Eigen::Vector3d::Constant (std::numeric_limits<double>::max ());
  s.box_max = -s.box_min;
  proj_min_ = s.box_min;
  proj_max_ = s.box_max;
}

bool
PointSpreadMeasure::far (const Eigen::Vector3d &p) const
{
  return (p.array () < far_lo_.array ()).any () || (p.array () > far_hi_.array ()).any ();
}

bool
PointSpreadMeasure::within (const float *xyz) const
{
  const Eigen::Vector3d p (xyz[0], xyz[1], xyz[2]);
  return p.allFinite () && !far (p);
}

void
PointSpreadMeasure::add (const float *xyz)
{
  if (empty_)
    return;
  PointSpread &s = s_;
  const Eigen::Vector3d p (xyz[0], xyz[1], xyz[2]);
  if (!p.allFinite ())
  {
    ++s.non_finite;
    return;
  }
  s.box_min = s.box_min.cwiseMin (p);
  s.box_max = s.box_max.cwiseMax (p);
  largest_ = std::max (largest_, p.cwiseAbs ().maxCoeff ());
  if (far (p))
  {
    ++s.far_points;
    return;
  }
  const Eigen::Vector3d q = axes_.transpose () * (p - mean_);
  proj_min_ = proj_min_.cwiseMin (q);
  proj_max_ = proj_max_.cwiseMax (q);
}

PointSpread
PointSpreadMeasure::result () const
{
  PointSpread s = s_;
  if (empty_)
    return s;
  const Eigen::Vector3d extent = proj_max_ - proj_min_;
  s.principal_extent = Eigen::Vector3d (extent[2], extent[1], extent[0]);
  s.rounding = 8 * double (std::numeric_limits<float>::epsilon ()) * largest_;
  return s;
}

PointSpread
measurePointSpread (std::size_t count, const PointVisitor &visit)
{
  const std::size_t step = PointSpreadMeasure::sampleStep (count);
  std::vector<Eigen::Vector3d> samples;
  std::size_t i = 0;
  visit ([&] (const float *p) {
    if (i++ % step == 0)
      PointSpreadMeasure::sample (samples, p);
  });
  const bool none = samples.empty ();
  PointSpreadMeasure m (count, std::move (samples));
  if (!none)
    visit ([&] (const float *xyz) { m.add (xyz); });
  return m.result ();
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
