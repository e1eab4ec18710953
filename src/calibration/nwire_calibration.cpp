#include <pcl_neural_sdf/calibration/nwire_calibration.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>
#include <pcl_neural_sdf/io/plus_config.h>
#include <pcl_neural_sdf/freehand/mask_to_points.h>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "calibration/calibration_solver.h"
#include "calibration/pose_velocity.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace pcl_neural_sdf
{
namespace
{
/** A set of frames with what every fit and measure needs of them: Probe→Reference, and the velocities when the
  * poses move with a time offset. */
struct FrameSet
{
  const std::vector<NWireFrame> *frames = nullptr;
  std::vector<Eigen::Matrix4d> probe_to_reference;
  std::vector<detail::PoseVelocity> velocity;  ///< zero unless built for a time offset

  FrameSet (const std::vector<NWireFrame> &f, bool with_velocity, int window) : frames (&f)
  {
    std::vector<double> times;
    for (const auto &fr : f)
    {
      probe_to_reference.push_back (fr.reference_to_tracker.inverse () * fr.probe_to_tracker);
      times.push_back (fr.timestamp);
    }
    if (!with_velocity)
      velocity.assign (f.size (), detail::PoseVelocity{});
    else
    {
      for (double t : times)
        if (!std::isfinite (t))
          throw std::invalid_argument ("N-wire calibration: a time offset needs every frame's timestamp, and a frame has none");
      velocity = detail::poseVelocities (probe_to_reference, times, std::max (1, window));
    }
  }
  std::size_t size () const { return frames->size (); }
  const NWireFrame &operator[] (std::size_t i) const { return (*frames)[i]; }
  /** Probe → Reference of frame i, taken dt after its timestamp. */
  Eigen::Matrix4d pose (std::size_t i, double dt) const { return detail::shiftedPose (probe_to_reference[i], velocity[i], dt); }
  /** Phantom → Probe of frame i: as PLUS computes it (ProbeToTracker⁻¹·ReferenceToTracker·PhantomToReference) at dt 0. */
  Eigen::Matrix4d phantomToProbe (const NWireData &data, std::size_t i, double dt) const
  {
    const NWireFrame &f = (*frames)[i];
    if (dt == 0)
      return f.probe_to_tracker.inverse () * f.reference_to_tracker * data.phantom_to_reference;
    return pose (i, dt).inverse () * data.phantom_to_reference;
  }
};

std::vector<std::size_t>
allFrames (std::size_t n)
{
  std::vector<std::size_t> v (n);
  std::iota (v.begin (), v.end (), 0);
  return v;
}

/** The middle wire's point of each (frame, N), in the Probe frame, with its dot: PLUS's measure. */
struct MiddlePoint
{
  Eigen::Vector2d pixel;
  Eigen::Vector3d probe;
};

std::vector<MiddlePoint>
middlePoints (const NWireData &data, const FrameSet &set, const std::vector<std::size_t> &which, double dt)
{
  std::vector<MiddlePoint> out;
  for (std::size_t i : which)
  {
    const NWireFrame &f = set[i];
    const Eigen::Matrix4d to_probe = set.phantomToProbe (data, i, dt);
    for (std::size_t p = 0; p < data.patterns.size (); ++p)
    {
      const auto &a = f.dots[3 * p], &b = f.dots[3 * p + 1], &c = f.dots[3 * p + 2];
      const Eigen::Vector3d w = middleWirePoint (data.patterns[p], a, b, c);
      out.push_back ({b, (to_probe * w.homogeneous ()).head<3> ()});
    }
  }
  return out;
}

/** One residual of the fit, in the Reference frame: the imaged dot against the middle wire's point (`dir` zero) or
  * against a wire line through `point` along the unit `dir` (the component across the line). The pose moves dt along
  * the frame's velocity (zero velocity: the pose itself). */
struct WireResidual
{
  Eigen::Vector2d pixel;
  Eigen::Matrix4d probe_to_reference;
  detail::PoseVelocity velocity;
  Eigen::Vector3d point, dir;
  template <typename T>
  bool operator() (const T *angle_axis, const T *translation, const T *scale, const T *dt, T *r) const
  {
    // scale = (sx, sy, shear)
    const T p[3] = {T (pixel.x ()) * scale[0] + T (pixel.y ()) * scale[2], T (pixel.y ()) * scale[1], T (0)};
    T q[3], x[3], y[3];
    ceres::AngleAxisRotatePoint (angle_axis, p, q);
    for (int k = 0; k < 3; ++k)
      q[k] += translation[k];
    for (int k = 0; k < 3; ++k)
      x[k] = T (probe_to_reference (k, 0)) * q[0] + T (probe_to_reference (k, 1)) * q[1] +
             T (probe_to_reference (k, 2)) * q[2] + T (probe_to_reference (k, 3));
    detail::moveAlongVelocity (x, probe_to_reference, velocity, dt, y);
    for (int k = 0; k < 3; ++k)
      r[k] = y[k] - T (point[k]);
    const T along = r[0] * T (dir[0]) + r[1] * T (dir[1]) + r[2] * T (dir[2]);
    for (int k = 0; k < 3; ++k)
      r[k] -= along * T (dir[k]);
    return true;
  }
};

/** A wire in the Reference frame: a point and the unit direction. */
std::pair<Eigen::Vector3d, Eigen::Vector3d>
wireInReference (const NWireData &data, const NWire &w)
{
  const Eigen::Vector3d a = (data.phantom_to_reference * w.front.homogeneous ()).head<3> (),
                        b = (data.phantom_to_reference * w.back.homogeneous ()).head<3> ();
  return {a, (b - a).normalized ()};
}

/** Dot i of frame `f` through ImageToProbe and `probe_to_reference`: its distance to its wire line. */
double
dotToWireDistance (const NWireData &data, const Eigen::Matrix4d &probe_to_reference, const Eigen::Matrix4d &image_to_probe,
                   const NWireFrame &f, std::size_t i)
{
  const auto line = wireInReference (data, data.patterns[i / 3].wires[i % 3]);
  const Eigen::Vector3d x = imageToFrame (probe_to_reference * image_to_probe, f.dots[i]) - line.first;
  return (x - x.dot (line.second) * line.second).norm ();
}

double
trimmedMean (std::vector<double> e, double keep)
{
  if (e.empty ())
    return 0;
  std::sort (e.begin (), e.end ());
  const std::size_t n = std::max<std::size_t> (1, std::size_t (std::floor (keep * e.size () + 0.5)));
  double s = 0;
  for (std::size_t i = 0; i < n; ++i)
    s += e[i];
  return s / n;
}
} // namespace

Eigen::Matrix4d
ImageToProbeParameters::matrix () const
{
  const double angle = angle_axis.norm ();
  const Eigen::Matrix3d R =
      angle > 0 ? Eigen::AngleAxisd (angle, angle_axis / angle).toRotationMatrix () : Eigen::Matrix3d::Identity ();
  Eigen::Matrix3d K = Eigen::Vector3d (scale[0], scale[1], 0.5 * (scale[0] + scale[1])).asDiagonal ();
  K (0, 1) = shear;
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity ();
  m.block<3, 3> (0, 0) = R * K;
  m.block<3, 1> (0, 3) = translation;
  return m;
}

double
imageCornerDistance (const Eigen::Matrix4d &a, const Eigen::Matrix4d &b, double u_max, double v_max)
{
  double worst = 0;
  for (double u : {0.0, u_max})
    for (double v : {0.0, v_max})
      worst = std::max (worst, ((a - b) * Eigen::Vector4d (u, v, 0, 1)).head<3> ().norm ());
  return worst;
}

ImageToProbeParameters
ImageToProbeParameters::fromMatrix (const Eigen::Matrix4d &m, bool with_shear)
{
  ImageToProbeParameters p;
  const Eigen::Vector3d c0 = m.block<3, 1> (0, 0);
  Eigen::Vector3d c1 = m.block<3, 1> (0, 1);
  if (with_shear && c0.norm () > 0)
  {
    p.shear = c1.dot (c0.normalized ());
    c1 -= p.shear * c0.normalized ();
  }
  p.scale = Eigen::Vector2d (c0.norm (), c1.norm ());
  if (!(p.scale.minCoeff () > 0))
    throw std::invalid_argument ("ImageToProbe: a zero pixel scale (degenerate matrix)");
  Eigen::Matrix3d A;
  A.col (0) = c0 / p.scale[0];
  A.col (1) = c1 / p.scale[1];
  A.col (2) = A.col (0).cross (A.col (1));
  Eigen::JacobiSVD<Eigen::Matrix3d> svd (A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU () * svd.matrixV ().transpose ();
  if (R.determinant () < 0)
  {
    Eigen::Matrix3d U = svd.matrixU ();
    U.col (2) *= -1;
    R = U * svd.matrixV ().transpose ();
  }
  const Eigen::AngleAxisd aa (R);
  p.angle_axis = aa.axis () * aa.angle ();
  p.translation = m.block<3, 1> (0, 3);
  return p;
}

Eigen::Vector3d
middleWirePoint (const NWirePattern &pattern, const Eigen::Vector2d &a, const Eigen::Vector2d &b, const Eigen::Vector2d &c)
{
  const auto &w0 = pattern.wires[0], &w1 = pattern.wires[1], &w2 = pattern.wires[2];
  const double ac = (a - c).norm ();
  if (!(ac > 0))
    throw std::invalid_argument ("N-wire: the two parallel wires' dots coincide");
  const double r = (a - b).norm () / ac;
  // The axis across the parallel wires, in the pattern's plane.
  const Eigen::Vector3d d0 = (w0.back - w0.front).normalized ();
  Eigen::Vector3d across = (w2.front - w0.front);
  across -= across.dot (d0) * d0;
  const double spacing = across.norm ();
  across /= spacing;
  const Eigen::Vector3d diag = w1.back - w1.front;
  const double slope = diag.dot (across);
  if (!(std::fabs (slope) > 1e-9 * diag.norm ()))
    throw std::invalid_argument ("N-wire: the middle wire " + w1.name + " is parallel to the others");
  const double t = (r * spacing - (w1.front - w0.front).dot (across)) / slope;
  return w1.front + t * diag;
}

namespace
{
/** PLUS's measure (and the 2D and dot-to-wire errors) of ImageToProbe on the frames `which` of `set`. */
CalibrationErrors
errorsOn (const NWireData &data, const FrameSet &set, const std::vector<std::size_t> &which, const Eigen::Matrix4d &image_to_probe,
          double dt)
{
  CalibrationErrors e;
  const auto pts = middlePoints (data, set, which, dt);
  e.points = pts.size ();
  for (const auto &p : pts)
  {
    const double d = (imageToFrame (image_to_probe, p.pixel) - p.probe).norm ();
    e.errors_mm.push_back (d);
    e.mean_mm += d / pts.size ();
    e.max_mm = std::max (e.max_mm, d);
  }
  for (double d : e.errors_mm)
    e.stddev_mm += (d - e.mean_mm) * (d - e.mean_mm);
  e.stddev_mm = e.points > 1 ? std::sqrt (e.stddev_mm / (e.points - 1)) : 0.0;
  e.trimmed_mean_mm = trimmedMean (e.errors_mm, 0.95);
  // 2D: where each wire crosses the image plane, in pixels, against its segmented dot; and each dot's distance to
  // its wire line.
  const Eigen::Matrix4d probe_to_image = image_to_probe.inverse ();
  for (const auto &pat : data.patterns)
    for (const auto &w : pat.wires)
      e.wire_names.push_back (w.name);
  e.wire_mean_px.assign (e.wire_names.size (), Eigen::Vector2d::Zero ());
  std::vector<int> counts (e.wire_names.size (), 0);
  std::size_t dots = 0;
  for (std::size_t fi : which)
  {
    const NWireFrame &f = set[fi];
    const Eigen::Matrix4d to_image = probe_to_image * set.phantomToProbe (data, fi, dt), pose = set.pose (fi, dt);
    for (std::size_t p = 0; p < data.patterns.size (); ++p)
      for (int k = 0; k < 3; ++k)
      {
        const std::size_t i = 3 * p + k;
        e.wire_line_mean_mm += dotToWireDistance (data, pose, image_to_probe, f, i);
        ++dots;
        const auto &w = data.patterns[p].wires[k];
        const Eigen::Vector3d f0 = (to_image * w.front.homogeneous ()).head<3> (),
                              f1 = (to_image * w.back.homogeneous ()).head<3> ();
        if (std::fabs (f1.z () - f0.z ()) < 1e-12)
          continue;
        const double t = -f0.z () / (f1.z () - f0.z ());
        const Eigen::Vector2d hit = (f0 + t * (f1 - f0)).head<2> ();
        e.wire_mean_px[i] += f.dots[i] - hit;
        ++counts[i];
      }
  }
  if (dots)
    e.wire_line_mean_mm /= dots;
  for (std::size_t i = 0; i < counts.size (); ++i)
    if (counts[i])
      e.wire_mean_px[i] /= counts[i];
  return e;
}

/** One solve of one setting on some frames; its parameter blocks live here, so the problem (kept for the
  * covariance) stays valid. */
struct NWireFit
{
  ImageToProbeParameters initial;
  double aa[3], t[3], s[3], dt = 0;
  std::unique_ptr<ceres::Problem> problem;
  int iterations = 0;
  std::string summary;

  ImageToProbeParameters parameters () const
  {
    ImageToProbeParameters p;
    p.angle_axis = Eigen::Vector3d (aa[0], aa[1], aa[2]);
    p.translation = Eigen::Vector3d (t[0], t[1], t[2]);
    p.scale = Eigen::Vector2d (s[0], s[1]);
    p.shear = s[2];
    return p;
  }
};

std::unique_ptr<NWireFit>
fitNWire (const NWireData &data, const FrameSet &set, const std::vector<std::size_t> &which, const NWireModel &model,
          const NWireCalibrationOptions &o)
{
  auto fit = std::make_unique<NWireFit> ();
  // Linear start: probe = c0·u + c1·v + t, three independent least-squares problems with design [u v 1].
  const auto pts = middlePoints (data, set, which, 0.0);
  Eigen::MatrixXd A (pts.size (), 3), B (pts.size (), 3);
  for (std::size_t i = 0; i < pts.size (); ++i)
  {
    A.row (i) << pts[i].pixel.x (), pts[i].pixel.y (), 1.0;
    B.row (i) = pts[i].probe.transpose ();
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr (A);
  if (qr.rank () < 3)
    throw std::invalid_argument ("N-wire calibration: the middle-wire dots are collinear in the image (degenerate frames)");
  const Eigen::MatrixXd X = qr.solve (B);  // rows: c0ᵀ, c1ᵀ, tᵀ
  Eigen::Matrix4d lin = Eigen::Matrix4d::Identity ();
  lin.block<3, 1> (0, 0) = X.row (0).transpose ();
  lin.block<3, 1> (0, 1) = X.row (1).transpose ();
  lin.block<3, 1> (0, 3) = X.row (2).transpose ();
  fit->initial = ImageToProbeParameters::fromMatrix (lin, model.shear);
  const ImageToProbeParameters &p = fit->initial;
  for (int k = 0; k < 3; ++k)
    fit->aa[k] = p.angle_axis[k], fit->t[k] = p.translation[k];
  fit->s[0] = p.scale[0], fit->s[1] = p.scale[1], fit->s[2] = p.shear;

  // Ceres: rotation (angle-axis), translation, two pixel scales (+ shear, + time offset); a Huber loss on each
  // residual. Then, as PLUS's own measure ignores the worst 5 % of points, re-solve without the worst trim_fraction of
  // the (frame, N) observations (least trimmed).
  const std::size_t npat = data.patterns.size ();
  auto solve = [&] (const std::vector<char> &use) {
    fit->problem.reset (new ceres::Problem);
    auto add = [&] (const WireResidual &r) {
      fit->problem->AddResidualBlock (new ceres::AutoDiffCostFunction<WireResidual, 3, 3, 3, 3, 1> (new WireResidual (r)),
                                      model.robust_scale_mm > 0 ? new ceres::HuberLoss (model.robust_scale_mm) : nullptr,
                                      fit->aa, fit->t, fit->s, &fit->dt);
    };
    for (std::size_t j = 0; j < which.size (); ++j)
    {
      const std::size_t fi = which[j];
      const NWireFrame &f = set[fi];
      for (std::size_t pi = 0; pi < npat; ++pi)
      {
        if (!use[j * npat + pi])
          continue;
        const auto &pattern = data.patterns[pi];
        if (model.residual == NWireResidual::wire_lines)
          for (int k = 0; k < 3; ++k)
          {
            const auto line = wireInReference (data, pattern.wires[k]);
            add ({f.dots[3 * pi + k], set.probe_to_reference[fi], set.velocity[fi], line.first, line.second});
          }
        else
        {
          const Eigen::Vector3d w = middleWirePoint (pattern, f.dots[3 * pi], f.dots[3 * pi + 1], f.dots[3 * pi + 2]);
          add ({f.dots[3 * pi + 1], set.probe_to_reference[fi], set.velocity[fi],
                (data.phantom_to_reference * w.homogeneous ()).head<3> (), Eigen::Vector3d::Zero ()});
        }
      }
    }
    if (!model.shear)
      fit->problem->SetManifold (fit->s, new ceres::SubsetManifold (3, {2}));
    if (!o.estimate_time_offset)
      fit->problem->SetParameterBlockConstant (&fit->dt);
    else
    {
      fit->problem->SetParameterLowerBound (&fit->dt, 0, -1.0);  // a latency of more than a second is not one
      fit->problem->SetParameterUpperBound (&fit->dt, 0, 1.0);
    }
    const ceres::Solver::Summary summary = detail::solveCalibration (*fit->problem, o.max_iterations, "N-wire calibration");
    fit->iterations += int (summary.iterations.size ());
    fit->summary = summary.BriefReport ();
  };
  std::vector<char> use (which.size () * npat, 1);
  solve (use);
  if (o.trim_fraction > 0)
  {
    const CalibrationErrors e = errorsOn (data, set, which, fit->parameters ().matrix (), fit->dt);
    std::vector<std::size_t> order (e.errors_mm.size ());
    std::iota (order.begin (), order.end (), 0);
    std::sort (order.begin (), order.end (), [&] (std::size_t a, std::size_t b) { return e.errors_mm[a] > e.errors_mm[b]; });
    const std::size_t drop = std::size_t (std::floor (o.trim_fraction * order.size () + 0.5));
    for (std::size_t k = 0; k < drop && k + 8 < order.size (); ++k)
      use[order[k]] = 0;
    solve (use);
  }
  return fit;
}

/** The candidate settings: every combination of what is automatic, explicit choices as given. */
std::vector<NWireModel>
candidateModels (const NWireCalibrationOptions &o)
{
  std::vector<double> losses;
  if (o.robust_scale_mm >= 0)
    losses.push_back (o.robust_scale_mm);
  else
    for (double c : o.robust_candidates_mm)
    {
      if (!(c >= 0) || !std::isfinite (c))
        throw std::invalid_argument ("N-wire calibration: a Huber scale candidate must be >= 0 (0 = least squares)");
      losses.push_back (c);
    }
  if (losses.empty ())
    throw std::invalid_argument ("N-wire calibration: no loss to choose from");
  std::vector<bool> shears;
  if (o.shear != NWireShear::with)
    shears.push_back (false);
  if (o.shear != NWireShear::without)
    shears.push_back (true);
  std::vector<NWireResidual> residuals;
  if (o.residual != NWireResidual::wire_lines)
    residuals.push_back (NWireResidual::middle_wire);
  if (o.residual != NWireResidual::middle_wire)
    residuals.push_back (NWireResidual::wire_lines);
  std::vector<NWireModel> out;
  for (NWireResidual r : residuals)
    for (bool sh : shears)
      for (double l : losses)
        out.push_back ({l, sh, r});
  return out;
}

/** Simplicity, for the choice among candidates within the tolerance: the middle wire before the wire lines, 8
  * parameters before 9, least squares before Huber, a wider Huber (closer to least squares) before a narrower one. */
std::tuple<int, int, int, double>
simplicity (const NWireModel &m)
{
  return {m.residual == NWireResidual::wire_lines, m.shear, m.robust_scale_mm > 0,
          m.robust_scale_mm > 0 ? -m.robust_scale_mm : 0.0};
}

std::string
mm (double v)
{
  std::ostringstream s;
  s.precision (4);
  s << std::fixed << v << " mm";
  return s.str ();
}

/** One setting's held-out error: fitted on each fold's training frames, its errors on the fold's held-out ones
  * (their 95 % trimmed mean over all folds, and per fold); a fit that fails is recorded as the failure. */
NWireCandidate
crossValidated (const NWireData &data, const FrameSet &set, const NWireModel &m,
                const std::vector<std::vector<std::size_t>> &train, const std::vector<std::vector<std::size_t>> &held,
                const NWireCalibrationOptions &o)
{
  NWireCandidate c;
  c.model = m;
  std::vector<double> errors;
  try
  {
    for (int k = 0; k < o.folds; ++k)
    {
      if (train[k].size () < o.min_frames)
        throw std::invalid_argument (std::to_string (train[k].size ()) + " training frames in a fold, at least " +
                                     std::to_string (o.min_frames) + " are needed");
      const auto fit = fitNWire (data, set, train[k], m, o);
      const CalibrationErrors e = errorsOn (data, set, held[k], fit->parameters ().matrix (), fit->dt);
      errors.insert (errors.end (), e.errors_mm.begin (), e.errors_mm.end ());
      c.fold_cv_mm.push_back (e.trimmed_mean_mm);
    }
    c.cv_mm = trimmedMean (errors, 0.95);
    c.cv_mean_mm = std::accumulate (errors.begin (), errors.end (), 0.0) / std::max<std::size_t> (1, errors.size ());
  }
  catch (const std::exception &e)
  {
    c.failure = e.what ();
  }
  return c;
}

/** The one-standard-error rule: a candidate is as good as the best unless it is worse by more than the standard
  * error of the paired per-fold differences (or the tolerance); then the simplest such candidate — and never one
  * worse than least squares by more than 1 %. Sets each candidate's standard_error_mm. */
std::size_t
oneStandardErrorChoice (std::vector<NWireCandidate> &candidates, std::size_t best, const NWireCalibrationOptions &o)
{
  double least_squares = std::numeric_limits<double>::infinity ();
  for (const auto &c : candidates)
    if (c.model.robust_scale_mm == 0 && std::isfinite (c.cv_mm))
      least_squares = std::min (least_squares, c.cv_mm);
  const NWireCandidate &b = candidates[best];
  for (auto &c : candidates)
  {
    if (!std::isfinite (c.cv_mm))
      continue;
    double mean = 0, var = 0;
    const std::size_t k = c.fold_cv_mm.size ();
    for (std::size_t f = 0; f < k; ++f)
      mean += (c.fold_cv_mm[f] - b.fold_cv_mm[f]) / k;
    for (std::size_t f = 0; f < k; ++f)
      var += std::pow (c.fold_cv_mm[f] - b.fold_cv_mm[f] - mean, 2) / std::max<std::size_t> (1, k - 1);
    c.standard_error_mm = std::sqrt (var / k);
  }
  auto acceptable = [&] (const NWireCandidate &c) {
    return std::isfinite (c.cv_mm) &&
           c.cv_mm <= b.cv_mm + std::max (std::max (0.0, o.selection_tolerance) * b.cv_mm, c.standard_error_mm) &&
           c.cv_mm <= 1.01 * least_squares;
  };
  std::size_t chosen = best;
  for (std::size_t i = 0; i < candidates.size (); ++i)
    if (acceptable (candidates[i]) && (!acceptable (candidates[chosen]) ||
                                           simplicity (candidates[i].model) < simplicity (candidates[chosen].model)))
      chosen = i;
  return chosen;
}

NWireModelSelection
selectModel (const NWireData &data, const FrameSet &set, const NWireCalibrationOptions &o)
{
  NWireModelSelection sel;
  const auto models = candidateModels (o);
  const bool automatic = models.size () > 1;
  if (o.folds == 0 && !automatic)
  {
    NWireCandidate c;
    c.model = models[0];
    sel.candidates.push_back (c);
    sel.reason = "as given: " + models[0].label () + " (not cross-validated)";
    return sel;
  }
  if (o.folds < 2)
    throw std::invalid_argument ("N-wire calibration: cross-validation needs at least 2 folds (or 0 with every setting given)");
  sel.folds = o.folds;
  sel.frame_fold = frameFolds (set.size (), o.folds);
  std::vector<std::vector<std::size_t>> train (o.folds), held (o.folds);
  for (std::size_t i = 0; i < set.size (); ++i)
    for (int k = 0; k < o.folds; ++k)
      (sel.frame_fold[i] == k ? held[k] : train[k]).push_back (i);
  for (const auto &m : models)
    sel.candidates.push_back (crossValidated (data, set, m, train, held, o));
  std::size_t best = sel.candidates.size ();
  for (std::size_t i = 0; i < sel.candidates.size (); ++i)
    if (std::isfinite (sel.candidates[i].cv_mm) && (best == sel.candidates.size () || sel.candidates[i].cv_mm < sel.candidates[best].cv_mm))
      best = i;
  if (best == sel.candidates.size ())
    throw std::invalid_argument ("N-wire calibration: every cross-validation fit failed: " + sel.candidates[0].failure);
  sel.chosen = oneStandardErrorChoice (sel.candidates, best, o);
  const NWireCandidate &ch = sel.candidates[sel.chosen], &bc = sel.candidates[best];
  std::ostringstream r;
  r << o.folds << "-fold cross-validation (contiguous in time) over " << set.size () << " calibration frames";
  if (!automatic)
  {
    r << ": " << ch.model.label () << " as given, held-out error " << mm (ch.cv_mm);
    sel.reason = r.str ();
    return sel;
  }
  r << ", " << sel.candidates.size () << " settings: chose " << ch.model.label () << " (held-out " << mm (ch.cv_mm) << ")";
  if (sel.chosen == best)
    r << ", the best";
  else
    r << ", the simplest within one standard error (" << mm (ch.standard_error_mm) << ") or " << 100 * o.selection_tolerance
      << " % of the best (" << bc.model.label () << ", " << mm (bc.cv_mm) << ")";
  // Least squares with the chosen parameterisation and residual, for comparison.
  for (const auto &c : sel.candidates)
    if (c.model.robust_scale_mm == 0 && c.model.shear == ch.model.shear && c.model.residual == ch.model.residual &&
        ch.model.robust_scale_mm > 0 && std::isfinite (c.cv_mm))
      r << "; least squares " << mm (c.cv_mm) << " (" << std::showpos << std::setprecision (2) << std::fixed
        << 100 * (c.cv_mm / ch.cv_mm - 1) << std::noshowpos << " %)";
  sel.reason = r.str ();
  return sel;
}

/** The warnings a user acts on: validation frames that disagree with the calibration frames. */
std::vector<std::string>
validationWarnings (const NWireCalibrationResult &r, const NWireCalibrationOptions &o)
{
  std::vector<std::string> w;
  if (!r.validation.points || !(r.calibration.trimmed_mean_mm > 0))
    return w;
  const char *cause = "the phantom registration (Phantom->Reference) changed between the two acquisitions, or images "
                      "and tracking are offset in time (try -estimate_time_offset)";
  const double ratio = r.validation.trimmed_mean_mm / r.calibration.trimmed_mean_mm;
  if (ratio > o.validation_ratio_warning)
  {
    std::ostringstream s;
    s.precision (4);
    s << std::fixed << "validation error " << r.validation.trimmed_mean_mm << " mm is " << std::setprecision (0)
      << 100 * (ratio - 1) << " % above the calibration error " << std::setprecision (4) << r.calibration.trimmed_mean_mm
      << " mm";
    if (std::isfinite (r.cross_validated_mm))
      s << " (held-out calibration frames: " << r.cross_validated_mm << " mm)";
    s << ": the validation frames disagree with the calibration frames; likely " << cause;
    w.push_back (s.str ());
  }
  for (std::size_t i = 0; i < r.validation.wire_mean_px.size (); ++i)
  {
    const Eigen::Vector2d shift = r.validation.wire_mean_px[i] - r.calibration.wire_mean_px[i];
    if (shift.norm () > o.wire_shift_warning_px)
    {
      std::ostringstream s;
      s.precision (2);
      s << std::fixed << "wire " << r.validation.wire_names[i] << ": the mean 2D offset moves by (" << shift.x () << ", "
        << shift.y () << ") px from the calibration to the validation frames (limit " << o.wire_shift_warning_px
        << " px); likely " << cause;
      w.push_back (s.str ());
    }
  }
  return w;
}
} // namespace

std::string
NWireModel::label () const
{
  std::ostringstream s;
  if (robust_scale_mm > 0)
    s << "Huber " << robust_scale_mm << " mm";
  else
    s << "least squares";
  s << ", " << (shear ? 9 : 8) << " parameters, " << (residual == NWireResidual::wire_lines ? "wire lines" : "middle wire");
  return s.str ();
}

std::vector<int>
frameFolds (std::size_t frames, int folds)
{
  if (folds < 2)
    throw std::invalid_argument ("N-wire cross-validation: at least 2 folds are needed");
  if (frames < std::size_t (folds))
    throw std::invalid_argument ("N-wire cross-validation: " + std::to_string (frames) + " calibration frames for " +
                                 std::to_string (folds) + " folds");
  std::vector<int> fold (frames);
  for (std::size_t i = 0; i < frames; ++i)
    fold[i] = int (i * std::size_t (folds) / frames);
  return fold;
}

std::vector<double>
wireLineDistances (const NWireData &data, const NWireFrame &frame, const Eigen::Matrix4d &image_to_probe)
{
  const Eigen::Matrix4d probe_to_reference = frame.reference_to_tracker.inverse () * frame.probe_to_tracker;
  std::vector<double> d;
  for (std::size_t i = 0; i < 3 * data.patterns.size () && i < frame.dots.size (); ++i)
    d.push_back (dotToWireDistance (data, probe_to_reference, image_to_probe, frame, i));
  return d;
}

CalibrationErrors
nwireErrors (const NWireData &data, const std::vector<NWireFrame> &frames, const Eigen::Matrix4d &image_to_probe,
             double time_offset_s, int velocity_window)
{
  const FrameSet set (frames, time_offset_s != 0, velocity_window);
  return errorsOn (data, set, allFrames (frames.size ()), image_to_probe, time_offset_s);
}

NWireCalibrationResult
calibrateNWire (const NWireData &data, const NWireCalibrationOptions &o)
{
  if (data.calibration.size () < o.min_frames)
    throw std::invalid_argument ("N-wire calibration: " + std::to_string (data.calibration.size ()) +
                                 " calibration frames, at least " + std::to_string (o.min_frames) + " are needed");
  if (!(o.trim_fraction >= 0 && o.trim_fraction < 0.5))
    throw std::invalid_argument ("N-wire calibration: the trim fraction must be in [0, 0.5)");
  const FrameSet cal (data.calibration, o.estimate_time_offset, o.velocity_window);
  NWireCalibrationResult res;
  res.selection = selectModel (data, cal, o);
  const NWireCandidate &chosen = res.selection.candidates[res.selection.chosen];
  res.model = chosen.model;
  res.cross_validated_mm = chosen.cv_mm;

  const auto fit = fitNWire (data, cal, allFrames (cal.size ()), res.model, o);
  res.initial = fit->initial;
  res.refined = fit->parameters ();
  res.time_offset_s = fit->dt;
  res.ceres_iterations = fit->iterations;
  res.ceres_summary = fit->summary;
  res.image_to_probe = res.refined.matrix ();
  res.calibration = errorsOn (data, cal, allFrames (cal.size ()), res.image_to_probe, res.time_offset_s);
  if (!data.validation.empty ())
    res.validation = nwireErrors (data, data.validation, res.image_to_probe, res.time_offset_s, o.velocity_window);
  for (std::size_t i = 0; i < res.calibration.errors_mm.size (); ++i)
    if (res.calibration.errors_mm[i] > o.outlier_mm)
      res.outliers.push_back ({i, res.calibration.errors_mm[i]});
  res.warnings = validationWarnings (res, o);

  // Uncertainty: (JᵀJ)⁻¹ scaled by the residual variance of the final problem.
  double cost = 0;
  ceres::Problem::EvaluateOptions eo;
  eo.apply_loss_function = false;
  fit->problem->Evaluate (eo, &cost, nullptr, nullptr, nullptr);
  std::vector<std::pair<double *, int>> blocks{{fit->aa, 3}, {fit->t, 3}, {fit->s, 3}};
  if (o.estimate_time_offset)
    blocks.push_back ({&fit->dt, 1});
  const int free = (res.model.shear ? 9 : 8) + (o.estimate_time_offset ? 1 : 0);
  const detail::Uncertainty u = detail::calibrationUncertainty (*fit->problem, blocks, 2 * cost,
                                                                std::size_t (fit->problem->NumResiduals ()), free, fit->s);
  res.parameter_stddev = u.stddev;
  // The scale block is (sx, sy, shear) even with the shear held constant (its variance is then 0, and dropped).
  if (!res.model.shear && res.parameter_stddev.size () > 8)
    res.parameter_stddev.erase (res.parameter_stddev.begin () + 8);
  res.poorly_conditioned = u.poorly_conditioned;
  res.conditioning_note = u.note;
  return res;
}

} // namespace pcl_neural_sdf
