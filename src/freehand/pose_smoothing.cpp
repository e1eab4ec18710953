#include <pcl_neural_sdf/freehand/pose_smoothing.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <vector>

namespace pcl_neural_sdf
{
namespace
{
Eigen::Vector3d
rotationVector (const Eigen::Matrix3d &r)
{
  const Eigen::AngleAxisd aa (r);
  return aa.angle () * aa.axis ();
}

Eigen::Matrix3d
rotationFromVector (const Eigen::Vector3d &v)
{
  const double a = v.norm ();
  return a < 1e-15 ? Eigen::Matrix3d::Identity () : Eigen::AngleAxisd (a, v / a).toRotationMatrix ();
}

/** Orthonormal rotation part of a rigid pose (the file's may carry rounding). */
Eigen::Matrix3d
rotationOf (const Eigen::Matrix4d &m)
{
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd (m.topLeftCorner<3, 3> (), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixU () * svd.matrixV ().transpose ();
  if (r.determinant () < 0)
  {
    Eigen::Matrix3d u = svd.matrixU ();
    u.col (2) *= -1;
    r = u * svd.matrixV ().transpose ();
  }
  return r;
}
} // namespace

PoseSmoothingStats
smoothTrackedPoses (TrackedSequence &seq, const std::string &name, int half_window)
{
  PoseSmoothingStats stats;
  if (half_window <= 0)
    return stats;
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < seq.frames.size (); ++i)
    if (seq.frames[i].validTransform (name))
      idx.push_back (i);
  const std::size_t n = idx.size ();
  if (n < 3)
    return stats;
  bool by_time = true;
  for (std::size_t k = 1; k < n && by_time; ++k)
    by_time = seq.frames[idx[k]].timestamp > seq.frames[idx[k - 1]].timestamp;
  std::vector<double> t (n);
  std::vector<Eigen::Matrix3d> r (n);
  std::vector<Eigen::Vector3d> p (n);
  for (std::size_t k = 0; k < n; ++k)
  {
    const Eigen::Matrix4d &m = seq.frames[idx[k]].transforms.at (name);
    t[k] = by_time ? seq.frames[idx[k]].timestamp : double (idx[k]);
    r[k] = rotationOf (m);
    p[k] = m.topRightCorner<3, 1> ();
  }

  double sum_t2 = 0, sum_a2 = 0;
  std::vector<Eigen::Matrix4d> out (n);
  for (std::size_t k = 0; k < n; ++k)
  {
    const std::size_t a = k >= std::size_t (half_window) ? k - half_window : 0, b = std::min (n - 1, k + half_window);
    const int m = int (b - a + 1), order = std::min (2, m - 1);
    // Abscissa centred on the frame and scaled by the window's span, so the normal equations stay well conditioned.
    const double span = std::max (std::fabs (t[b] - t[k]), std::fabs (t[k] - t[a]));
    Eigen::MatrixXd basis (m, order + 1);
    Eigen::MatrixXd values (m, 6);
    for (int j = 0; j < m; ++j)
    {
      const double x = (t[a + j] - t[k]) / span;
      for (int c = 0; c <= order; ++c)
        basis (j, c) = std::pow (x, c);
      values.block<1, 3> (j, 0) = p[a + j].transpose ();
      values.block<1, 3> (j, 3) = rotationVector (r[k].transpose () * r[a + j]).transpose ();
    }
    // The fit's value at x = 0 is its constant coefficient.
    const Eigen::MatrixXd coef = basis.colPivHouseholderQr ().solve (values);
    const Eigen::Vector3d pos = coef.block<1, 3> (0, 0).transpose ();
    const Eigen::Vector3d rot = coef.block<1, 3> (0, 3).transpose ();
    out[k] = Eigen::Matrix4d::Identity ();
    out[k].topLeftCorner<3, 3> () = r[k] * rotationFromVector (rot);
    out[k].topRightCorner<3, 1> () = pos;
    const double moved = (pos - p[k]).norm ();
    sum_t2 += moved * moved;
    sum_a2 += rot.squaredNorm ();
    stats.max_translation_mm = std::max (stats.max_translation_mm, moved);
  }
  for (std::size_t k = 0; k < n; ++k)
    seq.frames[idx[k]].transforms[name] = out[k];
  stats.frames = n;
  stats.rms_translation_mm = std::sqrt (sum_t2 / double (n));
  stats.rms_rotation_deg = std::sqrt (sum_a2 / double (n)) * 180.0 / M_PI;
  return stats;
}
} // namespace pcl_neural_sdf
