#include <pcl_neural_sdf/calibration/self_calibration.h>

#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/filters/voxel_occupancy.h>
#include <pcl_neural_sdf/freehand/majority_occupancy.h>
#include <pcl_neural_sdf/freehand/tracking_jumps.h>
#include <pcl_neural_sdf/meshing/iso_surface.h>

#include "calibration/calibration_solver.h"
#include "calibration/pose_velocity.h"
#include "freehand/sweep_pixels.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <random>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
using detail::BoundaryPoint;
using detail::SweepPixels;

/** The signed distance of the mapped pixel to the tangent plane (q, n) of its closest surface point. The pose is
  * taken dt later along the frame's velocity. */
struct SurfacePlaneResidual
{
  Eigen::Vector2d pixel;
  Eigen::Matrix4d pose;
  detail::PoseVelocity vel;
  Eigen::Vector3d q, n;
  double shear;
  template <typename T>
  bool operator() (const T *aa, const T *t, const T *s, const T *dt, T *r) const
  {
    T x[3], y[3];
    detail::imageToReference (aa, t, s, pixel, pose, x, shear);  // R·M·p + t
    detail::moveAlongVelocity (x, pose, vel, dt, y);
    r[0] = T (n.x ()) * (y[0] - T (q[0])) + T (n.y ()) * (y[1] - T (q[1])) + T (n.z ()) * (y[2] - T (q[2]));
    return true;
  }
};

/** The least variation of R_f·e over the frames for a unit e, as an angle: RMS ‖R_f e − mean‖ = 2 sin(θ/2). */
double
orientationSpreadDeg (const std::vector<Eigen::Matrix4d> &poses)
{
  Eigen::Matrix3d mean = Eigen::Matrix3d::Zero ();
  for (const auto &p : poses)
    mean += p.topLeftCorner<3, 3> () / double (poses.size ());
  Eigen::MatrixXd a (3 * poses.size (), 3);
  for (std::size_t i = 0; i < poses.size (); ++i)
    a.block<3, 3> (3 * i, 0) = poses[i].topLeftCorner<3, 3> () - mean;
  const double rms = Eigen::JacobiSVD<Eigen::MatrixXd> (a).singularValues ().minCoeff () / std::sqrt (double (poses.size ()));
  return 2.0 * std::asin (std::min (1.0, 0.5 * rms)) * 180.0 / M_PI;
}

Eigen::Matrix3d
rotation (const ImageToProbeParameters &p)
{
  return Eigen::AngleAxisd (p.angle_axis.norm (), p.angle_axis.normalized ()).toRotationMatrix ();
}

/** Largest move of the image corners and rotation angle between two ImageToProbe matrices. */
void
change (const ImageToProbeParameters &a, const ImageToProbeParameters &b, int w, int h, double &corner_mm, double &deg,
        double *centre_mm = nullptr)
{
  const Eigen::Matrix4d ma = a.matrix (), mb = b.matrix ();
  corner_mm = imageCornerDistance (ma, mb, w, h);
  if (centre_mm)
    *centre_mm = (imageToFrame (ma, Eigen::Vector2d (0.5 * w, 0.5 * h)) - imageToFrame (mb, Eigen::Vector2d (0.5 * w, 0.5 * h))).norm ();
  deg = Eigen::AngleAxisd (rotation (b) * rotation (a).transpose ()).angle () * 180.0 / M_PI;
}

/** The alternation's two halves for one sweep: the surface of a calibration, and the point-to-plane fit of the
  * calibration to a surface. With a temporal offset the poses move along their velocities (`setOffset`). */
class SelfConsistency
{
public:
  SelfConsistency (const SweepPixels &sweep, const SelfCalibrationOptions &o)
    : s_ (sweep), o_ (o),
      velocity_ (o.estimate_time_offset ? detail::poseVelocities (sweep.poses, sweep.times, std::max (1, o.velocity_window))
                                        : std::vector<detail::PoseVelocity> (sweep.poses.size ())),
      current_ (sweep.poses), x_ (sweep.boundary.size (), 3)
  {
    iso_.setHoleFillingRadius (o.hole_radius);
    iso_.setGaussianSigma (o.sigma);
  }

  void setOffset (double dt)
  {
    for (std::size_t f = 0; f < s_.poses.size (); ++f)
      current_[f] = detail::shiftedPose (s_.poses[f], velocity_[f], dt);
  }

  /** The majority vote of the frames. A voxel is inside when more than half of the pixels that fall into it (over
    * every frame whose image plane passes through it) are mask pixels. With a wrong calibration the views disagree
    * and this surface lies between them, so the fit pulls them together; the union of the masks (the ISO-surface
    * baseline) would be their envelope, and fitting to it pulls the views apart (measured: the corner error grew
    * from 5 to 18 mm). */
  pcl::PolygonMesh surface (const ImageToProbeParameters &p) const
  {
    const Eigen::Matrix4d m = p.matrix ();
    std::vector<Eigen::Matrix4d> a (s_.poses.size ());
    for (std::size_t f = 0; f < s_.poses.size (); ++f)
      a[f] = current_[f] * m;
    const OccupancyVolume v = majorityVoteOccupancy (a, s_.pixels, s_.regions, o_.voxel_mm);
    pcl::PolygonMesh mesh;
    iso_.reconstruct (v, mesh);
    return mesh;
  }

  /** The self-consistency measure J: the mean distance of the boundary points to the surface, each capped at
    * max_distance (a truncated loss: moving points out of reach cannot lower it); and the inlier count. */
  double evaluate (const ImageToProbeParameters &p, const PointToSurfaceDistance &dist, std::size_t &inliers)
  {
    mapBoundary (p);
    dist.closestPoints (x_, q_, n_);
    return detail::cappedMeanDistance (x_, q_, o_.max_distance_mm, inliers);
  }

  /** Point-to-plane ICP of the calibration (and the offset) on `dist`'s surface, closest points renewed each
    * iteration. */
  void fit (const PointToSurfaceDistance &dist, double shear, ImageToProbeParameters &p, double &dt)
  {
    for (int it = 0; it < o_.icp_iterations; ++it)
    {
      setOffset (dt);
      mapBoundary (p);
      dist.closestPoints (x_, q_, n_);
      ceres::Problem problem;
      std::size_t used = 0;
      for (std::size_t i = 0; i < s_.boundary.size (); ++i)
      {
        if ((x_.row (i) - q_.row (i)).norm () > o_.max_distance_mm || n_.row (i).squaredNorm () == 0)
          continue;
        const std::size_t f = s_.boundary[i].frame;
        auto *cost = new ceres::AutoDiffCostFunction<SurfacePlaneResidual, 1, 3, 3, 2, 1> (new SurfacePlaneResidual{
            s_.boundary[i].pixel, s_.poses[f], velocity_[f], q_.row (i).transpose (), n_.row (i).transpose (), shear});
        problem.AddResidualBlock (cost, o_.robust_scale_mm > 0 ? new ceres::HuberLoss (o_.robust_scale_mm) : nullptr,
                                  p.angle_axis.data (), p.translation.data (), p.scale.data (), &dt);
        ++used;
      }
      if (used < 10)
        throw std::invalid_argument ("self-calibration: fewer than 10 boundary points lie within " +
                                     std::to_string (o_.max_distance_mm) + " mm of the reconstructed surface");
      if (!o_.estimate_scale)
        problem.SetParameterBlockConstant (p.scale.data ());
      if (!o_.estimate_time_offset)
        problem.SetParameterBlockConstant (&dt);
      detail::solveCalibration (problem, o_.max_ceres_iterations, "self-calibration");
    }
  }

private:
  void mapBoundary (const ImageToProbeParameters &p)
  {
    const Eigen::Matrix4d m = p.matrix ();
    for (std::size_t i = 0; i < s_.boundary.size (); ++i)
      x_.row (i) = imageToFrame (current_[s_.boundary[i].frame] * m, s_.boundary[i].pixel).transpose ();
  }

  const SweepPixels &s_;
  const SelfCalibrationOptions &o_;
  std::vector<detail::PoseVelocity> velocity_;
  std::vector<Eigen::Matrix4d> current_;  ///< the poses at the offset in use
  OccupancyIsoSurface iso_;
  Eigen::MatrixX3d x_, q_, n_;            ///< mapped boundary points, their closest surface points and normals
};

/** The surface of a calibration with its distance query (built once per accepted surface, used by the next fit). */
struct Surface
{
  pcl::PolygonMesh mesh;
  std::unique_ptr<PointToSurfaceDistance> distance;
  double j = 0;
  std::size_t inliers = 0;
};

Surface
surfaceOf (SelfConsistency &sc, const ImageToProbeParameters &p)
{
  Surface s;
  s.mesh = sc.surface (p);
  s.distance = std::make_unique<PointToSurfaceDistance> (s.mesh);
  s.j = sc.evaluate (p, *s.distance, s.inliers);
  return s;
}
} // namespace

SelfCalibrationResult
refineCalibrationBySelfConsistency (const TrackedSequence &seq, const MaskToPointCloud &mapper, const SelfCalibrationOptions &o)
{
  if (!(o.voxel_mm > 0) || o.rounds < 1 || o.icp_iterations < 1 || !(o.max_distance_mm > 0) || o.max_points < 10)
    throw std::invalid_argument ("self-calibration: voxel and max distance must be > 0, rounds and iterations >= 1, "
                                 "at least 10 points");
  // The fit assumes the frames image one object: poses jumping metres apart cannot be right (and would span a grid
  // of metres, rebuilt every round).
  const std::string jumps = trackingJumps (seq);
  if (!jumps.empty ())
    throw std::invalid_argument ("self-calibration needs a continuous sweep: " + jumps);
  SelfCalibrationResult res;
  res.initial = mapper.getImageToProbe ();
  if (!isRigid (res.initial, true))
    throw std::invalid_argument ("self-calibration: the initial ImageToProbe is degenerate");

  SweepPixels sweep = detail::sweepPixels (seq, mapper, o.max_distance_mm, true);
  res.mask_points = sweep.mask_points;
  res.frames = sweep.poses.size ();
  res.boundary_points = sweep.boundary.size ();
  if (sweep.poses.empty ())
    throw std::invalid_argument ("self-calibration: no frame has usable transforms");
  if (sweep.boundary.size () < 10)
    throw std::invalid_argument ("self-calibration: the masks have no boundary (empty masks?)");
  res.orientation_spread_deg = orientationSpreadDeg (sweep.poses);
  if (res.orientation_spread_deg < o.min_orientation_spread_deg)
  {
    res.poorly_conditioned = true;
    res.conditioning_note = "the probe's orientation varies by only " + std::to_string (res.orientation_spread_deg) +
                            " deg about some direction (limit " + std::to_string (o.min_orientation_spread_deg) +
                            "): a calibration error along it moves every frame alike and cannot be seen from the scan; "
                            "sweep from several directions";
  }
  detail::keepSeededSubset (sweep.boundary, o.max_points, o.seed);

  SelfConsistency sc (sweep, o);
  res.initial_parameters = ImageToProbeParameters::fromMatrix (res.initial, true);
  ImageToProbeParameters p = res.initial_parameters;
  double dt = 0;
  Surface current = surfaceOf (sc, p);
  res.residual_before_mm = current.j;
  for (int round = 0; round < o.rounds; ++round)
  {
    SelfCalibrationRound r;
    r.points = current.inliers;
    r.residual_mm = current.j;
    ImageToProbeParameters fit = p;
    double fit_dt = dt;
    sc.fit (*current.distance, res.initial_parameters.shear, fit, fit_dt);
    // The surface moves with the calibration, and a fit to a biased surface (voxels, smoothing) can drift: a step
    // counts only if the sweep then agrees better with its own new surface (J falls); else half the step, twice.
    bool accepted = false;
    double step = 1.0;
    const ImageToProbeParameters before = p;
    const double dt_before = dt;
    for (int trial = 0; trial < 3 && !accepted; ++trial, step *= 0.5)
    {
      ImageToProbeParameters t = p;
      t.angle_axis += step * (fit.angle_axis - p.angle_axis);
      t.translation += step * (fit.translation - p.translation);
      t.scale += step * (fit.scale - p.scale);
      const double tdt = dt + step * (fit_dt - dt);
      sc.setOffset (tdt);
      Surface trial_surface = surfaceOf (sc, t);
      if (trial_surface.j < current.j)
      {
        accepted = true;
        p = t;
        dt = tdt;
        current = std::move (trial_surface);
      }
    }
    sc.setOffset (dt);  // the accepted offset (the trials moved it)
    r.residual_after_mm = current.j;
    r.step = accepted ? 2 * step : 0.0;
    r.time_offset_s = dt;
    change (before, p, seq.width, seq.height, r.corner_change_mm, r.rotation_change_deg);
    res.rounds.push_back (r);
    if (!accepted || (r.corner_change_mm < o.tolerance_mm && std::abs (dt - dt_before) < 1e-3))
    {
      res.converged = true;
      break;
    }
  }
  res.surface = current.mesh;
  res.residual_after_mm = current.j;
  res.time_offset_s = dt;
  res.refined = p;
  res.image_to_probe = p.matrix ();
  // The image z column maps no pixel, but configs carry it: keep the initial one, turned with the rotation change.
  res.image_to_probe.block<3, 1> (0, 2) = rotation (p) * rotation (res.initial_parameters).transpose () * res.initial.block<3, 1> (0, 2);
  change (res.initial_parameters, p, seq.width, seq.height, res.corner_change_mm, res.rotation_change_deg,
          &res.centre_change_mm);
  return res;
}

} // namespace pcl_neural_sdf
