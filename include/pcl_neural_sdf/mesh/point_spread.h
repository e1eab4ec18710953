// How a set of points fills space, and the clouds no closed surface can be fitted to (flat, on a line, a few points
// far away from the rest): refused before any grid is sized from their bounding box.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <functional>
#include <vector>

namespace pcl_neural_sdf
{
/** Bounding box, the box of the central 99 % of the points (0.5 and 99.5 percentiles per axis) and the extents along
  * the principal axes, in the points' units. */
struct PointSpread
{
  std::size_t points = 0;
  Eigen::Vector3d box_min = Eigen::Vector3d::Zero (), box_max = Eigen::Vector3d::Zero ();
  Eigen::Vector3d core_min = Eigen::Vector3d::Zero (), core_max = Eigen::Vector3d::Zero ();
  /** Extent (max − min of the projections) along each principal axis, largest first. */
  Eigen::Vector3d principal_extent = Eigen::Vector3d::Zero ();
  /** What float rounding of these coordinates can move a point: a thinner extent is no extent. */
  double rounding = 0;
  /** Points more than 1000 core spans outside the core box (left out of the principal extents). */
  std::size_t far_points = 0;
  /** Points with a NaN or infinite coordinate (left out of everything above). */
  std::size_t non_finite = 0;
};

/** `count` points, x y z at xyz[i * stride], xyz[i * stride + 1], xyz[i * stride + 2] (stride in floats: 3 for a
  * PointMatrix, 4 for pcl::PointXYZ). Two passes; the percentiles and the principal
  * axes from at most 10⁶ evenly spaced points. */
PointSpread measurePointSpread (const float *xyz, std::size_t count, std::size_t stride);

/** Calls its argument with x y z of every point of a set, in the same order each time. */
using PointVisitor = std::function<void (const std::function<void (const float *xyz)> &)>;

/** The same for `count` points that `visit` produces (twice) instead of an array: points computed on the fly, e.g. a
  * sweep's Eq. 1 points, which are never held all at once. */
PointSpread measurePointSpread (std::size_t count, const PointVisitor &visit);

/** measurePointSpread's two passes, for a caller that produces the points itself and knows which of them can be
  * extreme (the ends of a row of pixels mapped by an affine map): first every sampleStep ()-th point of the set's
  * order, then add () each point that may lie on the box or the principal extents — all of them where unsure. */
class PointSpreadMeasure
{
public:
  /** The samples' stride for a set of `count` points (at most 10⁶ samples). */
  static std::size_t sampleStep (std::size_t count);
  /** Adds the point to `samples` where it is finite. Out of line on purpose: GCC 12 at -O3 took the doubles a float
    * point was rounded from for two of its coordinates where it could see both (a caller's float xyz[3] from doubles,
    * then a Vector3d of it), so samples depended on the caller's inlining. */
  static void sample (std::vector<Eigen::Vector3d> &samples, const float *xyz);
  /** `count` points in all; `samples`: the finite ones of every sampleStep (count)-th. */
  PointSpreadMeasure (std::size_t count, std::vector<Eigen::Vector3d> samples);
  /** Finite and within the far limits: what add () would take into the box. */
  bool within (const float *xyz) const;
  /** A point of the second pass (the non-finite and far ones counted). */
  void add (const float *xyz);
  PointSpread result () const;

private:
  bool far (const Eigen::Vector3d &p) const;

  PointSpread s_;
  Eigen::Matrix3d axes_ = Eigen::Matrix3d::Identity ();
  Eigen::Vector3d mean_ = Eigen::Vector3d::Zero (), far_lo_, far_hi_, proj_min_, proj_max_;
  double largest_ = 0;
  bool empty_ = true;
};

/** Throws std::invalid_argument when no closed surface can be fitted to the points: all in one plane ("lie in one
  * plane: thickness 0 over a span of 40"), on one line, or a few far outside the rest (more than 1000 times the
  * span of the central 99 %: a sensor's no-return value or mixed units) — each with the numbers — or when any
  * coordinate is NaN or infinite. */
void checkPointsSpanAVolume (const PointSpread &spread);
} // namespace pcl_neural_sdf
