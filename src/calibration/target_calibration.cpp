#include <pcl_neural_sdf/calibration/target_calibration.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>
#include <pcl_neural_sdf/freehand/mask_to_points.h>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "calibration/calibration_solver.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
/** Probe → Reference of a frame. */
Eigen::Matrix4d
probeToReference (const TrackedImagePoints &f)
{
  return f.reference_to_tracker.inverse () * f.probe_to_tracker;
}

using detail::imageToReference;

struct PointTargetResidual
{
  Eigen::Vector2d pixel;
  Eigen::Matrix4d probe_to_ref;
  template <typename T>
  bool operator() (const T *aa, const T *t, const T *s, const T *target, T *r) const
  {
    T x[3];
    imageToReference (aa, t, s, pixel, probe_to_ref, x);
    for (int k = 0; k < 3; ++k)
      r[k] = x[k] - target[k];
    return true;
  }
};

struct PlaneResidual
{
  Eigen::Vector2d pixel;
  Eigen::Matrix4d probe_to_ref;
  template <typename T>
  bool operator() (const T *aa, const T *t, const T *s, const T *normal, const T *offset, T *r) const
  {
    T x[3];
    imageToReference (aa, t, s, pixel, probe_to_ref, x);
    r[0] = normal[0] * x[0] + normal[1] * x[1] + normal[2] * x[2] - offset[0];
    return true;
  }
};

std::size_t
countPoints (const std::vector<TrackedImagePoints> &frames)
{
  std::size_t n = 0;
  for (const auto &f : frames)
    n += f.pixels.size ();
  return n;
}

void
finish (TargetCalibrationResult &res, const std::vector<double> &errors)
{
  res.points = errors.size ();
  double s = 0, s2 = 0;
  for (double e : errors)
  {
    s += std::fabs (e);
    s2 += e * e;
    res.max_mm = std::max (res.max_mm, std::fabs (e));
  }
  res.mean_mm = s / std::max<std::size_t> (1, errors.size ());
  res.rms_mm = std::sqrt (s2 / std::max<std::size_t> (1, errors.size ()));
}
} // namespace

TargetCalibrationResult
calibratePointTarget (const std::vector<TrackedImagePoints> &frames, const TargetCalibrationOptions &o)
{
  if (frames.size () < o.min_frames)
    throw std::invalid_argument ("point-target calibration: " + std::to_string (frames.size ()) + " frames, at least " +
                                 std::to_string (o.min_frames) + " are needed");
  // Linear start: R_i (c0 u + c1 v + c2) + t_i = X, unknowns (c0, c1, c2, X): 12, three equations per dot.
  const std::size_t n = countPoints (frames);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero (3 * n, 12);
  Eigen::VectorXd b (3 * n);
  std::size_t row = 0;
  for (const auto &f : frames)
  {
    const Eigen::Matrix4d P = probeToReference (f);
    const Eigen::Matrix3d R = P.block<3, 3> (0, 0);
    for (const auto &px : f.pixels)
    {
      A.block<3, 3> (row, 0) = R * px.x ();
      A.block<3, 3> (row, 3) = R * px.y ();
      A.block<3, 3> (row, 6) = R;
      A.block<3, 3> (row, 9) = -Eigen::Matrix3d::Identity ();
      b.segment<3> (row) = -P.block<3, 1> (0, 3);
      row += 3;
    }
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr (A);
  if (qr.rank () < 12)
    throw std::invalid_argument ("point-target calibration: the poses do not determine the linear start (rank " +
                                 std::to_string (qr.rank ()) + " of 12): rotate the probe about different axes");
  const Eigen::VectorXd x = qr.solve (b);
  Eigen::Matrix4d lin = Eigen::Matrix4d::Identity ();
  lin.block<3, 1> (0, 0) = x.segment<3> (0);
  lin.block<3, 1> (0, 1) = x.segment<3> (3);
  lin.block<3, 1> (0, 3) = x.segment<3> (6);
  TargetCalibrationResult res;
  res.initial = ImageToProbeParameters::fromMatrix (lin);
  double aa[3], t[3], s[2], target[3];
  Eigen::Map<Eigen::Vector3d> {aa} = res.initial.angle_axis;
  Eigen::Map<Eigen::Vector3d> {t} = res.initial.translation;
  Eigen::Map<Eigen::Vector2d> {s} = res.initial.scale;
  Eigen::Map<Eigen::Vector3d> {target} = x.segment<3> (9);

  ceres::Problem problem;
  for (const auto &f : frames)
  {
    const Eigen::Matrix4d P = probeToReference (f);
    for (const auto &px : f.pixels)
      problem.AddResidualBlock (new ceres::AutoDiffCostFunction<PointTargetResidual, 3, 3, 3, 2, 3> (new PointTargetResidual{px, P}),
                                o.robust_scale_mm > 0 ? new ceres::HuberLoss (o.robust_scale_mm) : nullptr, aa, t, s, target);
  }
  res.ceres_summary = detail::solveCalibration (problem, o.max_iterations, "calibration").BriefReport ();
  res.refined.angle_axis = Eigen::Map<Eigen::Vector3d> (aa);
  res.refined.translation = Eigen::Map<Eigen::Vector3d> (t);
  res.refined.scale = Eigen::Map<Eigen::Vector2d> (s);
  res.image_to_probe = res.refined.matrix ();
  res.target = Eigen::Map<Eigen::Vector3d> (target);
  std::vector<double> errors;
  double sum2 = 0;
  for (const auto &f : frames)
  {
    const Eigen::Matrix4d M = probeToReference (f) * res.image_to_probe;
    for (const auto &px : f.pixels)
    {
      errors.push_back ((imageToFrame (M, px) - res.target).norm ());
      sum2 += errors.back () * errors.back ();
    }
  }
  finish (res, errors);
  const detail::Uncertainty u = detail::calibrationUncertainty (problem, {{aa, 3}, {t, 3}, {s, 2}, {target, 3}}, sum2, 3 * n, 11, s);
  if (u.rank_deficient)
    throw std::invalid_argument ("point-target calibration is degenerate: " + u.note);
  res.parameter_stddev = u.stddev;
  res.poorly_conditioned = u.poorly_conditioned;
  res.conditioning_note = u.note;
  return res;
}

TargetCalibrationResult
calibratePlane (const std::vector<TrackedImagePoints> &frames, const ImageToProbeParameters &initial,
                const TargetCalibrationOptions &o)
{
  if (frames.size () < o.min_frames)
    throw std::invalid_argument ("plane calibration: " + std::to_string (frames.size ()) + " frames, at least " +
                                 std::to_string (o.min_frames) + " are needed");
  const std::size_t n = countPoints (frames);
  TargetCalibrationResult res;
  res.initial = initial;
  double aa[3], t[3], s[2], normal[3], offset[1];
  Eigen::Map<Eigen::Vector3d> {aa} = initial.angle_axis;
  Eigen::Map<Eigen::Vector3d> {t} = initial.translation;
  Eigen::Map<Eigen::Vector2d> {s} = initial.scale;
  // The plane through the initial points: their centroid and the direction of least spread.
  std::vector<Eigen::Vector3d> pts;
  const Eigen::Matrix4d M0 = initial.matrix ();
  for (const auto &f : frames)
    for (const auto &px : f.pixels)
      pts.push_back (imageToFrame (probeToReference (f) * M0, px));
  Eigen::Vector3d c = Eigen::Vector3d::Zero ();
  for (const auto &p : pts)
    c += p / double (pts.size ());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero ();
  for (const auto &p : pts)
    cov += (p - c) * (p - c).transpose ();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es (cov);
  Eigen::Map<Eigen::Vector3d> {normal} = es.eigenvectors ().col (0);
  offset[0] = es.eigenvectors ().col (0).dot (c);

  ceres::Problem problem;
  for (const auto &f : frames)
  {
    const Eigen::Matrix4d P = probeToReference (f);
    for (const auto &px : f.pixels)
      problem.AddResidualBlock (new ceres::AutoDiffCostFunction<PlaneResidual, 1, 3, 3, 2, 3, 1> (new PlaneResidual{px, P}),
                                o.robust_scale_mm > 0 ? new ceres::HuberLoss (o.robust_scale_mm) : nullptr, aa, t, s, normal,
                                offset);
  }
  problem.SetManifold (normal, new ceres::SphereManifold<3> ());
  res.ceres_summary = detail::solveCalibration (problem, o.max_iterations, "calibration").BriefReport ();
  res.refined.angle_axis = Eigen::Map<Eigen::Vector3d> (aa);
  res.refined.translation = Eigen::Map<Eigen::Vector3d> (t);
  res.refined.scale = Eigen::Map<Eigen::Vector2d> (s);
  res.image_to_probe = res.refined.matrix ();
  res.target = Eigen::Map<Eigen::Vector3d> (normal).normalized ();
  res.plane_offset = offset[0];
  std::vector<double> errors;
  double sum2 = 0;
  for (const auto &f : frames)
  {
    const Eigen::Matrix4d M = probeToReference (f) * res.image_to_probe;
    for (const auto &px : f.pixels)
    {
      errors.push_back (res.target.dot (imageToFrame (M, px)) - res.plane_offset);
      sum2 += errors.back () * errors.back ();
    }
  }
  finish (res, errors);
  // 11 free parameters: the normal has 2 on the sphere, its 3 ambient variances are reported.
  const detail::Uncertainty u = detail::calibrationUncertainty (problem, {{aa, 3}, {t, 3}, {s, 2}, {normal, 3}}, sum2, n, 11, s);
  if (u.rank_deficient)
    throw std::invalid_argument ("plane calibration is degenerate: " + u.note);
  res.parameter_stddev = u.stddev;
  res.poorly_conditioned = u.poorly_conditioned;
  res.conditioning_note = u.note;
  return res;
}

} // namespace pcl_neural_sdf
