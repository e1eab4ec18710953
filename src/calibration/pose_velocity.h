// Internal: tracker latency for the calibrations that estimate it (self-consistency, N-wire). A frame's pose is moved
// dt along its least-squares velocity, first order, as a function Ceres can differentiate in dt. Includes Ceres:
// never included by public headers.
#pragma once

#include <ceres/rotation.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
/** A frame's probe velocity (output frame): translation mm/s, rotation rad/s (world-frame rotation vector). */
struct PoseVelocity
{
  Eigen::Vector3d v = Eigen::Vector3d::Zero (), w = Eigen::Vector3d::Zero ();
};

/** `x`, a point already mapped by `pose`, as the pose taken dt later maps it: R(dt) = exp([w]·dt)·R,
  * t(dt) = t + v·dt, i.e. rotated by w·dt about the pose's origin and moved by v·dt. */
template <typename T>
void
moveAlongVelocity (const T *x, const Eigen::Matrix4d &pose, const PoseVelocity &vel, const T *dt, T *y)
{
  const Eigen::Vector3d t0 = pose.topRightCorner<3, 1> ();
  const T local[3] = {x[0] - T (t0[0]), x[1] - T (t0[1]), x[2] - T (t0[2])};
  const T w[3] = {T (vel.w.x ()) * dt[0], T (vel.w.y ()) * dt[0], T (vel.w.z ()) * dt[0]};
  ceres::AngleAxisRotatePoint (w, local, y);
  for (int k = 0; k < 3; ++k)
    y[k] += T (t0[k]) + T (vel.v[k]) * dt[0];
}

/** The pose at dt after the frame's timestamp (first order along its velocity). */
inline Eigen::Matrix4d
shiftedPose (const Eigen::Matrix4d &pose, const PoseVelocity &vel, double dt)
{
  if (dt == 0)
    return pose;
  Eigen::Matrix4d m = pose;
  const Eigen::Vector3d w = vel.w * dt;
  if (w.norm () > 0)
    m.topLeftCorner<3, 3> () = Eigen::AngleAxisd (w.norm (), w.normalized ()).toRotationMatrix () * pose.topLeftCorner<3, 3> ();
  m.topRightCorner<3, 1> () += vel.v * dt;
  return m;
}

/** Velocities by least-squares slopes over ±window frames of the same sweep (frames closer in time than 3 median
  * intervals; tracking noise makes neighbour differences useless). Frames in time order. */
inline std::vector<PoseVelocity>
poseVelocities (const std::vector<Eigen::Matrix4d> &poses, const std::vector<double> &times, int window)
{
  const std::size_t n = poses.size ();
  std::vector<PoseVelocity> out (n);
  if (n < 2)
    return out;
  std::vector<double> gaps;
  for (std::size_t i = 1; i < n; ++i)
    gaps.push_back (std::abs (times[i] - times[i - 1]));
  std::nth_element (gaps.begin (), gaps.begin () + gaps.size () / 2, gaps.end ());
  const double gap_limit = 3 * std::max (1e-9, gaps[gaps.size () / 2]);
  for (std::size_t i = 0; i < n; ++i)
  {
    std::size_t a = i, b = i;
    while (a > 0 && i - a < std::size_t (window) && std::abs (times[a] - times[a - 1]) < gap_limit)
      --a;
    while (b + 1 < n && b - i < std::size_t (window) && std::abs (times[b + 1] - times[b]) < gap_limit)
      ++b;
    if (b == a)
      continue;
    const Eigen::Matrix3d ri = poses[i].topLeftCorner<3, 3> ();
    double st = 0, stt = 0;
    Eigen::Vector3d sx = Eigen::Vector3d::Zero (), stx = Eigen::Vector3d::Zero (), sw = Eigen::Vector3d::Zero (),
                    stw = Eigen::Vector3d::Zero ();
    const double m = double (b - a + 1);
    for (std::size_t j = a; j <= b; ++j)
    {
      const double t = times[j] - times[i];
      const Eigen::AngleAxisd d (Eigen::Matrix3d (poses[j].topLeftCorner<3, 3> () * ri.transpose ()));
      const Eigen::Vector3d rv = d.angle () * d.axis (), x = poses[j].topRightCorner<3, 1> ();
      st += t;
      stt += t * t;
      sx += x;
      stx += t * x;
      sw += rv;
      stw += t * rv;
    }
    const double den = stt - st * st / m;
    if (den <= 0)
      continue;
    out[i].v = (stx - st * sx / m) / den;
    out[i].w = (stw - st * sw / m) / den;
  }
  return out;
}
} // namespace detail
} // namespace pcl_neural_sdf
