#include <pcl_neural_sdf/calibration/self_calibration.h>

#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/filters/voxel_occupancy.h>
#include <pcl_neural_sdf/freehand/majority_occupancy.h>
#include <pcl_neural_sdf/freehand/tracking_jumps.h>
#include <pcl_neural_sdf/meshing/iso_surface.h>

#include "calibration/calibration_solver.h"
#include "calibration/pose_velocity.h"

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
/** One mask-boundary pixel and the pose of its frame (probe → output frame). */
struct BoundaryPoint
{
  Eigen::Vector2d pixel;
  std::size_t frame;
};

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

  // The poses alone (probe → output frame) and each frame's selected pixels; boundary = selected with an unselected
  // 4-neighbour inside the image (the image border is not the object's).
  MaskToPointCloud pose_only = mapper;
  pose_only.setImageToProbe (Eigen::Matrix4d::Identity ());
  std::vector<Eigen::Matrix4d> poses;
  std::vector<double> times;
  std::vector<std::vector<Eigen::Vector2d>> pixels;
  std::vector<BoundaryPoint> boundary;
  std::vector<Eigen::Vector4i> regions;  ///< per frame: the selected pixels' bounding box (x0, y0, x1, y1), dilated
  const int w = seq.width, h = seq.height;
  for (std::size_t i = 0; i < seq.frames.size (); i += std::size_t (mapper.getFrameInterval ()))
  {
    const TrackedFrame &f = seq.frames[i];
    if (mapper.getCoordinateFrame () == MaskToPointCloud::Frame::Reference && f.validTransform ("ImageToReference"))
      throw std::invalid_argument ("self-calibration: frame " + std::to_string (i) +
                                   " has an ImageToReference: the calibration is not separable from its pose");
    Eigen::Matrix4d pose;
    if (!pose_only.frameMatrix (f, pose))
      continue;
    const auto sel = mapper.selectedPixels (f, w, h);
    std::vector<Eigen::Vector2d> px;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
      {
        if (!sel[std::size_t (y) * w + x])
          continue;
        px.emplace_back (x, y);
        const bool edge = (x > 0 && !sel[std::size_t (y) * w + x - 1]) || (x + 1 < w && !sel[std::size_t (y) * w + x + 1]) ||
                          (y > 0 && !sel[std::size_t (y - 1) * w + x]) || (y + 1 < h && !sel[std::size_t (y + 1) * w + x]);
        if (edge)
          boundary.push_back ({Eigen::Vector2d (x, y), poses.size ()});
      }
    res.mask_points += px.size ();
    regions.push_back (voteRegion (px, w, h, res.initial, o.max_distance_mm));
    poses.push_back (pose);
    times.push_back (f.timestamp);
    pixels.push_back (std::move (px));
  }
  res.frames = poses.size ();
  res.boundary_points = boundary.size ();
  if (poses.empty ())
    throw std::invalid_argument ("self-calibration: no frame has usable transforms");
  if (boundary.size () < 10)
    throw std::invalid_argument ("self-calibration: the masks have no boundary (empty masks?)");
  res.orientation_spread_deg = orientationSpreadDeg (poses);
  if (res.orientation_spread_deg < o.min_orientation_spread_deg)
  {
    res.poorly_conditioned = true;
    res.conditioning_note = "the probe's orientation varies by only " + std::to_string (res.orientation_spread_deg) +
                            " deg about some direction (limit " + std::to_string (o.min_orientation_spread_deg) +
                            "): a calibration error along it moves every frame alike and cannot be seen from the scan; "
                            "sweep from several directions";
  }
  if (boundary.size () > o.max_points)  // a seeded random subset, kept in frame order
  {
    std::mt19937_64 rng (o.seed);
    std::vector<std::size_t> idx (boundary.size ());
    std::iota (idx.begin (), idx.end (), 0);
    std::shuffle (idx.begin (), idx.end (), rng);
    idx.resize (o.max_points);
    std::sort (idx.begin (), idx.end ());
    std::vector<BoundaryPoint> kept;
    for (std::size_t i : idx)
      kept.push_back (boundary[i]);
    boundary.swap (kept);
  }

  // With a temporal offset the poses move along their velocities; `current` holds them for the offset in use.
  const std::vector<detail::PoseVelocity> velocity = o.estimate_time_offset ? detail::poseVelocities (poses, times, std::max (1, o.velocity_window))
                                                                    : std::vector<detail::PoseVelocity> (poses.size ());
  std::vector<Eigen::Matrix4d> current = poses;
  auto setOffset = [&] (double dt) {
    for (std::size_t f = 0; f < poses.size (); ++f)
      current[f] = detail::shiftedPose (poses[f], velocity[f], dt);
  };

  // The surface of a calibration: the majority vote of the frames. A voxel is inside when more than half of the
  // pixels that fall into it (over every frame whose image plane passes through it) are mask pixels. With a wrong
  // calibration the views disagree and this surface lies between them, so the fit pulls them together; the union
  // of the masks (the ISO-surface baseline) would be their envelope, and fitting to it pulls the views apart
  // (measured: the corner error grew from 5 to 18 mm).
  OccupancyIsoSurface iso;
  iso.setHoleFillingRadius (o.hole_radius);
  iso.setGaussianSigma (o.sigma);
  auto surface = [&] (const ImageToProbeParameters &p) {
    const Eigen::Matrix4d m = p.matrix ();
    std::vector<Eigen::Matrix4d> a (poses.size ());
    for (std::size_t f = 0; f < poses.size (); ++f)
      a[f] = current[f] * m;
    const OccupancyVolume v = majorityVoteOccupancy (a, pixels, regions, o.voxel_mm);
    pcl::PolygonMesh mesh;
    iso.reconstruct (v, mesh);
    return mesh;
  };
  Eigen::MatrixX3d x (boundary.size (), 3), q, n;
  auto mapBoundary = [&] (const ImageToProbeParameters &p) {
    const Eigen::Matrix4d m = p.matrix ();
    for (std::size_t i = 0; i < boundary.size (); ++i)
      x.row (i) = imageToFrame (current[boundary[i].frame] * m, boundary[i].pixel).transpose ();
  };
  // The self-consistency measure J: the mean distance of the boundary points to the surface, each capped at
  // max_distance (a truncated loss: moving points out of reach cannot lower it); and the inlier count.
  auto consistency = [&] (std::size_t &inliers) {
    double sum = 0;
    inliers = 0;
    for (Eigen::Index i = 0; i < x.rows (); ++i)
    {
      const double d = (x.row (i) - q.row (i)).norm ();
      inliers += d <= o.max_distance_mm;
      sum += std::min (d, o.max_distance_mm);
    }
    return sum / double (x.rows ());
  };
  auto evaluate = [&] (const ImageToProbeParameters &p, const PointToSurfaceDistance &dist, std::size_t &inliers) {
    mapBoundary (p);
    dist.closestPoints (x, q, n);
    return consistency (inliers);
  };

  res.initial_parameters = ImageToProbeParameters::fromMatrix (res.initial, true);
  ImageToProbeParameters p = res.initial_parameters;
  const double shear = p.shear;
  double dt = 0;
  pcl::PolygonMesh mesh = surface (p);
  auto dist = std::make_unique<PointToSurfaceDistance> (mesh);  // built once per accepted surface, used by the next fit
  std::size_t inliers = 0;
  double j = evaluate (p, *dist, inliers);
  res.residual_before_mm = j;
  for (int round = 0; round < o.rounds; ++round)
  {
    // (1) Point-to-plane ICP of the calibration on the current surface (closest points renewed each iteration).
    SelfCalibrationRound r;
    r.points = inliers;
    r.residual_mm = j;
    ImageToProbeParameters fit = p;
    double fit_dt = dt;
    {
      for (int it = 0; it < o.icp_iterations; ++it)
      {
        setOffset (fit_dt);
        mapBoundary (fit);
        dist->closestPoints (x, q, n);
        ceres::Problem problem;
        std::size_t used = 0;
        for (std::size_t i = 0; i < boundary.size (); ++i)
        {
          if ((x.row (i) - q.row (i)).norm () > o.max_distance_mm || n.row (i).squaredNorm () == 0)
            continue;
          const std::size_t f = boundary[i].frame;
          auto *cost = new ceres::AutoDiffCostFunction<SurfacePlaneResidual, 1, 3, 3, 2, 1> (new SurfacePlaneResidual{
              boundary[i].pixel, poses[f], velocity[f], q.row (i).transpose (), n.row (i).transpose (), shear});
          problem.AddResidualBlock (cost, o.robust_scale_mm > 0 ? new ceres::HuberLoss (o.robust_scale_mm) : nullptr,
                                    fit.angle_axis.data (), fit.translation.data (), fit.scale.data (), &fit_dt);
          ++used;
        }
        if (used < 10)
          throw std::invalid_argument ("self-calibration: fewer than 10 boundary points lie within " +
                                       std::to_string (o.max_distance_mm) + " mm of the reconstructed surface");
        if (!o.estimate_scale)
          problem.SetParameterBlockConstant (fit.scale.data ());
        if (!o.estimate_time_offset)
          problem.SetParameterBlockConstant (&fit_dt);
        detail::solveCalibration (problem, o.max_ceres_iterations, "self-calibration");
      }
    }
    // (2) The surface moves with the calibration, and a fit to a biased surface (voxels, smoothing) can drift: a step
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
      setOffset (tdt);
      pcl::PolygonMesh m = surface (t);
      auto d = std::make_unique<PointToSurfaceDistance> (m);
      std::size_t in = 0;
      const double jt = evaluate (t, *d, in);
      if (jt < j)
      {
        accepted = true;
        p = t;
        dt = tdt;
        mesh = std::move (m);
        dist = std::move (d);
        j = jt;
        inliers = in;
      }
    }
    setOffset (dt);  // the accepted offset (the trials moved it)
    r.residual_after_mm = j;
    r.step = accepted ? 2 * step : 0.0;
    change (before, p, w, h, r.corner_change_mm, r.rotation_change_deg);
    res.rounds.push_back (r);
    r.time_offset_s = dt;
    if (!accepted || (r.corner_change_mm < o.tolerance_mm && std::abs (dt - dt_before) < 1e-3))
    {
      res.converged = true;
      break;
    }
  }
  res.surface = mesh;
  res.residual_after_mm = j;
  res.time_offset_s = dt;
  res.refined = p;
  res.image_to_probe = p.matrix ();
  // The image z column maps no pixel, but configs carry it: keep the initial one, turned with the rotation change.
  res.image_to_probe.block<3, 1> (0, 2) = rotation (p) * rotation (res.initial_parameters).transpose () * res.initial.block<3, 1> (0, 2);
  change (res.initial_parameters, p, w, h, res.corner_change_mm, res.rotation_change_deg, &res.centre_change_mm);
  return res;
}

} // namespace pcl_neural_sdf
