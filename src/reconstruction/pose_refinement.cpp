#include <pcl_neural_sdf/reconstruction/pose_refinement.h>

#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/filters/voxel_occupancy.h>
#include <pcl_neural_sdf/freehand/majority_occupancy.h>
#include <pcl_neural_sdf/freehand/pose_smoothing.h>
#include <pcl_neural_sdf/freehand/sweep_direction.h>
#include <pcl_neural_sdf/freehand/tracking_jumps.h>
#include <pcl_neural_sdf/meshing/iso_surface.h>

#include "freehand/sweep_pixels.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
using detail::SweepPixels;

Eigen::Matrix3d
rotationOf (const Eigen::Vector3d &w)
{
  const double a = w.norm ();
  return a > 0 ? Eigen::AngleAxisd (a, w / a).toRotationMatrix () : Eigen::Matrix3d::Identity ();
}

Eigen::Matrix4d
correctionMatrix (const double *omega, const double *t, const Eigen::Vector3d &c)
{
  const Eigen::Matrix3d r = rotationOf (Eigen::Vector3d (omega[0], omega[1], omega[2]));
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity ();
  m.topLeftCorner<3, 3> () = r;
  m.topRightCorner<3, 1> () = c - r * c + Eigen::Vector3d (t[0], t[1], t[2]);
  return m;
}

/** The alternation's state: the sweep, its boundary points mapped with the input poses, the corrections. */
class PoseFit
{
public:
  /** `coherence`: how parallel the frames are (sweepDirection), for the automatic closing. */
  PoseFit (const SweepPixels &s, const MaskSequence &ms, const PoseRefinementOptions &o, double coherence)
    : s_ (s), o_ (o), w_ (ms.sequence.width), h_ (ms.sequence.height), image_to_probe_ (ms.mapper.getImageToProbe ()),
      runs_ (ms.mapper.runs (ms.sequence)), omega_ (3 * s.poses.size (), 0.0), t_ (3 * s.poses.size (), 0.0)
  {
    // The runs' frames are the sweep's (the same frame interval and transform checks); matched by sequence index.
    for (const auto &fr : runs_.frames)
    {
      const auto it = std::lower_bound (s.sequence_index.begin (), s.sequence_index.end (), fr.frame);
      if (it == s.sequence_index.end () || *it != fr.frame)
        throw std::logic_error ("pose refinement: frame " + std::to_string (fr.frame) + " has runs but no pose");
      run_frame_.push_back (std::size_t (it - s.sequence_index.begin ()));
    }
    iso_.setHoleFillingRadius (o.hole_radius >= 0 ? o.hole_radius : coherence >= 0.9 ? 1 : 0);
    iso_.setGaussianSigma (o.sigma);
    // The calibration's correction acts in the probe frame, about the image centre there: boundary points are kept
    // in probe coordinates and mapped by each frame's probe → output matrix.
    const Eigen::Matrix4d probe_to_image = image_to_probe_.inverse ();
    for (const auto &m : s.image_to_output)
    {
      probe_to_output_.push_back (m * probe_to_image);
      centre_.push_back (imageToFrame (m, Eigen::Vector2d (0.5 * w_, 0.5 * h_)));
    }
    probe_centre_ = imageToFrame (image_to_probe_, Eigen::Vector2d (0.5 * w_, 0.5 * h_));
    xp_.resize (s.boundary.size (), 3);
    for (std::size_t i = 0; i < s.boundary.size (); ++i)
      xp_.row (i) = imageToFrame (image_to_probe_, s.boundary[i].pixel).transpose ();
    mapCalibration ();
    // Consecutive frames are tied unless a pause (another sweep of a multi-view sequence) or a step back in time
    // lies between them: where the pose smoothing starts a new run.
    const double median = medianFrameInterval (s.times);
    for (std::size_t f = 1; f < s.times.size (); ++f)
    {
      const double dt = s.times[f] - s.times[f - 1];
      tied_.push_back (!(median > 0) || (dt > 0 && !isRecordingPause (dt, median)));
    }
  }

  std::size_t frames () const { return s_.poses.size (); }
  std::vector<double> &omega () { return omega_; }
  std::vector<double> &translation () { return t_; }
  Eigen::Vector3d omega (std::size_t f) const { return Eigen::Vector3d (omega_[3 * f], omega_[3 * f + 1], omega_[3 * f + 2]); }
  Eigen::Vector3d translation (std::size_t f) const { return Eigen::Vector3d (t_[3 * f], t_[3 * f + 1], t_[3 * f + 2]); }

  Eigen::Matrix4d correction (std::size_t f) const { return correctionMatrix (&omega_[3 * f], &t_[3 * f], centre_[f]); }
  /** The calibration's correction D (probe frame): the refined ImageToProbe is D · ImageToProbe. */
  Eigen::Matrix4d calibration () const { return correctionMatrix (wc_.data (), tc_.data (), probe_centre_); }
  std::array<double, 3> &calibrationRotation () { return wc_; }
  std::array<double, 3> &calibrationTranslation () { return tc_; }
  /** After the calibration's parameters changed: the boundary points in the output frame, uncorrected per frame. */
  void mapCalibration ()
  {
    const Eigen::Matrix4d d = calibration ();
    x0_.resize (xp_.rows (), 3);
    for (std::size_t i = 0; i < s_.boundary.size (); ++i)
    {
      const Eigen::Vector4d p = probe_to_output_[s_.boundary[i].frame] * (d * xp_.row (i).transpose ().homogeneous ());
      x0_.row (i) = p.head<3> ().transpose ();
    }
  }

  /** The majority vote of the corrected frames (from their runs of mask pixels along the rows), and its
    * ISO-surface. */
  pcl::PolygonMesh surface ()
  {
    const Eigen::Matrix4d refined_image_to_probe = calibration () * image_to_probe_;
    for (std::size_t k = 0; k < runs_.frames.size (); ++k)
      runs_.frames[k].image_to_output = correction (run_frame_[k]) * probe_to_output_[run_frame_[k]] * refined_image_to_probe;
    const OccupancyVolume v = majorityVoteOccupancy (runs_, w_, h_, image_to_probe_, o_.voxel_mm, o_.max_distance_mm);
    pcl::PolygonMesh mesh;
    iso_.reconstruct (v, mesh);
    return mesh;
  }

  /** J: the mean distance of the corrected boundary points to `dist`'s surface, each capped at max_distance; the
    * inlier count; the closest points and normals kept for a fit. */
  double evaluate (const PointToSurfaceDistance &dist, std::size_t &inliers)
  {
    mapBoundary ();
    dist.closestPoints (x_, q_, n_);
    return detail::cappedMeanDistance (x_, q_, o_.max_distance_mm, inliers);
  }

  /** Point-to-plane ICP of every frame's correction on `dist`'s surface, under the priors: closest points renewed
    * icp_iterations times, each a robust (Huber, by iteratively reweighted) Gauss–Newton solve of the sparse normal
    * equations — one 6 × 6 block a frame, its neighbours' blocks coupled by the step prior. Not Ceres: a process that
    * loads Debian's Ceres binds LibTorch's sgemm_ to ATLAS (3× slower training), and this runs before the learner. */
  void fit (const PointToSurfaceDistance &dist)
  {
    const double inv_b = 1.0 / o_.boundary_sigma_mm, deg = M_PI / 180.0, huber = o_.robust_scale_mm * inv_b;
    const double wr = 1.0 / std::pow (o_.rotation_sigma_deg * deg, 2), wt = 1.0 / std::pow (o_.position_sigma_mm, 2);
    const double sr = 1.0 / std::pow (o_.step_sigma_deg * deg, 2), st = 1.0 / std::pow (o_.step_sigma_mm, 2);
    const double cr = 1.0 / std::pow (o_.calibration_sigma_deg * deg, 2), ct = 1.0 / std::pow (o_.calibration_sigma_mm, 2);
    const bool joint = o_.refine_calibration;
    const Eigen::Index n6 = Eigen::Index (6 * frames ()), n = n6 + (joint ? 6 : 0);  // the calibration's 6 last
    for (int it = 0; it < o_.icp_iterations; ++it)
    {
      mapBoundary ();
      dist.closestPoints (x_, q_, n_);
      std::vector<std::size_t> used;
      for (std::size_t i = 0; i < s_.boundary.size (); ++i)
        if (nearSurface (Eigen::Index (i)))
          used.push_back (i);
      for (int gn = 0; gn < o_.max_solver_iterations; ++gn)
      {
        std::vector<Eigen::Matrix<double, 6, 6>> block (frames (), Eigen::Matrix<double, 6, 6>::Zero ()),
            coupling (joint ? frames () : 0, Eigen::Matrix<double, 6, 6>::Zero ());  // frame × calibration
        Eigen::Matrix<double, 6, 6> calib = Eigen::Matrix<double, 6, 6>::Zero ();
        Eigen::VectorXd g = Eigen::VectorXd::Zero (n);
        const Eigen::Matrix3d rc = rotationOf (Eigen::Vector3d (wc_[0], wc_[1], wc_[2]));
        for (std::size_t i : used)
        {
          const std::size_t f = s_.boundary[i].frame;
          const Eigen::Vector3d v = rotationOf (omega (f)) * (x0_.row (i).transpose () - centre_[f]);
          const Eigen::Vector3d y = v + centre_[f] + translation (f), n = n_.row (i).transpose ();
          const double r = inv_b * n.dot (y - q_.row (i).transpose ());
          const double w = std::abs (r) <= huber ? 1.0 : huber / std::abs (r);  // Huber by reweighting
          Eigen::Matrix<double, 6, 1> j;
          j << inv_b * v.cross (n), inv_b * n;  // d r / d(left rotation δ, translation)
          block[f].noalias () += w * j * j.transpose ();
          g.segment<6> (6 * f) += w * r * j;
          if (joint)
          {
            // d r / d(the calibration's left rotation δ about the probe centre, its translation), in the probe frame.
            const Eigen::Vector3d m = (rotationOf (omega (f)) * probe_to_output_[f].topLeftCorner<3, 3> ()).transpose () * n;
            const Eigen::Vector3d u = rc * (xp_.row (i).transpose () - probe_centre_);
            Eigen::Matrix<double, 6, 1> jc;
            jc << inv_b * u.cross (m), inv_b * m;
            calib.noalias () += w * jc * jc.transpose ();
            coupling[f].noalias () += w * j * jc.transpose ();
            g.segment<6> (n6) += w * r * jc;
          }
        }
        std::vector<Eigen::Triplet<double>> h;
        for (std::size_t f = 0; f < frames (); ++f)
        {
          block[f].diagonal () += (Eigen::Matrix<double, 6, 1> () << wr, wr, wr, wt, wt, wt).finished ();
          g.segment<3> (6 * f) += wr * omega (f);
          g.segment<3> (6 * f + 3) += wt * translation (f);
          if (f > 0 && tied_[f - 1])
          {
            const Eigen::Vector3d dw = omega (f) - omega (f - 1), dt = translation (f) - translation (f - 1);
            for (int k = 0; k < 6; ++k)
            {
              const double s = k < 3 ? sr : st;
              block[f] (k, k) += s;
              block[f - 1] (k, k) += s;
              h.emplace_back (Eigen::Index (6 * f + k), Eigen::Index (6 * (f - 1) + k), -s);
              h.emplace_back (Eigen::Index (6 * (f - 1) + k), Eigen::Index (6 * f + k), -s);
            }
            g.segment<3> (6 * f) += sr * dw;
            g.segment<3> (6 * (f - 1)) -= sr * dw;
            g.segment<3> (6 * f + 3) += st * dt;
            g.segment<3> (6 * (f - 1) + 3) -= st * dt;
          }
        }
        for (std::size_t f = 0; f < frames (); ++f)
          for (int a = 0; a < 6; ++a)
            for (int b = 0; b < 6; ++b)
            {
              if (block[f] (a, b) != 0)
                h.emplace_back (Eigen::Index (6 * f + a), Eigen::Index (6 * f + b), block[f] (a, b));
              if (joint && coupling[f] (a, b) != 0)
              {
                h.emplace_back (Eigen::Index (6 * f + a), n6 + b, coupling[f] (a, b));
                h.emplace_back (n6 + b, Eigen::Index (6 * f + a), coupling[f] (a, b));
              }
            }
        if (joint)
        {
          calib.diagonal () += (Eigen::Matrix<double, 6, 1> () << cr, cr, cr, ct, ct, ct).finished ();
          g.segment<3> (n6) += cr * Eigen::Vector3d (wc_[0], wc_[1], wc_[2]);
          g.segment<3> (n6 + 3) += ct * Eigen::Vector3d (tc_[0], tc_[1], tc_[2]);
          for (int a = 0; a < 6; ++a)
            for (int b = 0; b < 6; ++b)
              h.emplace_back (n6 + a, n6 + b, calib (a, b));
        }
        Eigen::SparseMatrix<double> hm (n, n);
        hm.setFromTriplets (h.begin (), h.end ());
        const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver (hm);
        if (solver.info () != Eigen::Success)
          throw std::runtime_error ("pose refinement: the normal equations are singular");
        const Eigen::VectorXd step = solver.solve (-g);
        double largest = 0;
        for (std::size_t f = 0; f < frames (); ++f)
        {
          // The rotation step is a left increment: R ← exp(δ)·R (for corrections of a few degrees the prior's
          // rotation vector moves by δ to first order).
          const Eigen::AngleAxisd aa (rotationOf (step.segment<3> (6 * f)) * rotationOf (omega (f)));
          const Eigen::Vector3d w = aa.angle () * aa.axis ();
          for (int k = 0; k < 3; ++k)
          {
            omega_[3 * f + k] = w[k];
            t_[3 * f + k] += step[Eigen::Index (6 * f + 3 + k)];
          }
          largest = std::max (largest, step.segment<3> (6 * f + 3).norm () + 50.0 * step.segment<3> (6 * f).norm ());
        }
        if (joint)
        {
          const Eigen::AngleAxisd aa (rotationOf (step.segment<3> (n6)) * rc);
          const Eigen::Vector3d w = aa.angle () * aa.axis ();
          for (int k = 0; k < 3; ++k)
          {
            wc_[std::size_t (k)] = w[k];
            tc_[std::size_t (k)] += step[n6 + 3 + k];
          }
          largest = std::max (largest, step.segment<3> (n6 + 3).norm () + 50.0 * step.segment<3> (n6).norm ());
          mapCalibration ();
        }
        if (largest < 1e-4)  // a tenth of a micrometre at 50 mm: converged
          break;
      }
    }
  }

  /** How well the boundary constrains each rigid motion of the whole sweep: the eigenvalues of Σ JᵀJ, J = [((x − x̄) ×
    * n)ᵀ / L, nᵀ] (L the points' RMS distance from their centroid x̄), ascending, each over the largest; zeros where
    * there is nothing to measure. */
  std::vector<double> observabilitySpectrum () const
  {
    std::vector<double> spectrum (6, 0.0);
    if (x_.rows () == 0)
      return spectrum;
    const Eigen::RowVector3d mean = x_.colwise ().mean ();
    const double l = std::sqrt ((x_.rowwise () - mean).rowwise ().squaredNorm ().mean ());
    if (!(l > 0))
      return spectrum;
    Eigen::Matrix<double, 6, 6> info = Eigen::Matrix<double, 6, 6>::Zero ();
    for (Eigen::Index i = 0; i < x_.rows (); ++i)
    {
      if (!nearSurface (i))
        continue;
      const Eigen::Vector3d n = n_.row (i).transpose (), d = (x_.row (i) - mean).transpose ();
      Eigen::Matrix<double, 6, 1> j;
      j << d.cross (n) / l, n;
      info += j * j.transpose ();
    }
    const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> (info).eigenvalues ();
    for (int k = 0; k < 6 && ev[5] > 0; ++k)
      spectrum[std::size_t (k)] = std::max (0.0, ev[k]) / ev[5];
    return spectrum;
  }

  /** Per frame the RMS move of the image corners between another set of corrections (frames' and calibration's)
    * and the current one. */
  std::vector<double> cornerChange (const std::vector<double> &omega_a, const std::vector<double> &t_a,
                                    const std::array<double, 3> &wc_a, const std::array<double, 3> &tc_a) const
  {
    std::vector<double> out (frames ());
    const Eigen::Vector2d corners[4] = {{0, 0}, {double (w_), 0}, {0, double (h_)}, {double (w_), double (h_)}};
    const Eigen::Matrix4d da = correctionMatrix (wc_a.data (), tc_a.data (), probe_centre_) * image_to_probe_,
                          db = calibration () * image_to_probe_;
    for (std::size_t f = 0; f < frames (); ++f)
    {
      const Eigen::Matrix4d a = correctionMatrix (&omega_a[3 * f], &t_a[3 * f], centre_[f]) * probe_to_output_[f] * da;
      const Eigen::Matrix4d b = correction (f) * probe_to_output_[f] * db;
      double sum = 0;
      for (const auto &c : corners)
        sum += (imageToFrame (a, c) - imageToFrame (b, c)).squaredNorm ();
      out[f] = std::sqrt (sum / 4);
    }
    return out;
  }

private:
  /** Boundary point i (as last mapped) is within max_distance of its closest surface point, with a normal there. */
  bool nearSurface (Eigen::Index i) const
  {
    return (x_.row (i) - q_.row (i)).norm () <= o_.max_distance_mm && n_.row (i).squaredNorm () > 0;
  }

  void mapBoundary ()
  {
    x_.resize (x0_.rows (), 3);
    for (std::size_t i = 0; i < s_.boundary.size (); ++i)
    {
      const std::size_t f = s_.boundary[i].frame;
      x_.row (i) = (rotationOf (omega (f)) * (x0_.row (i).transpose () - centre_[f]) + centre_[f] + translation (f)).transpose ();
    }
  }

  const SweepPixels &s_;
  const PoseRefinementOptions &o_;
  int w_, h_;
  Eigen::Matrix4d image_to_probe_;
  std::vector<Eigen::Matrix4d> probe_to_output_;  ///< per frame: the input's image → output times ProbeToImage
  Eigen::Vector3d probe_centre_;   ///< the image centre in the probe frame: the calibration correction's pivot
  Eigen::MatrixX3d xp_;            ///< the boundary points in the probe frame (the input's ImageToProbe)
  std::array<double, 3> wc_{{0, 0, 0}}, tc_{{0, 0, 0}};  ///< the calibration's correction (rad, mm)
  MaskToPointCloud::SequenceRuns runs_;  ///< the masks' pixels as runs: what the rounds vote with
  std::vector<std::size_t> run_frame_;   ///< per frame of runs_: its index in s_
  std::vector<double> omega_, t_;  ///< per frame: angle-axis (rad) and translation (mm) of the correction
  std::vector<Eigen::Vector3d> centre_;
  std::vector<bool> tied_;         ///< tied_[f - 1]: frames f − 1 and f share the step prior
  OccupancyIsoSurface iso_;
  Eigen::MatrixX3d x0_, x_, q_, n_;
};

double
rms (const std::vector<double> &v, double *max = nullptr)
{
  double s = 0, m = 0;
  for (double x : v)
  {
    s += x * x;
    m = std::max (m, x);
  }
  if (max)
    *max = m;
  return v.empty () ? 0.0 : std::sqrt (s / double (v.size ()));
}

std::string
percent (double x)
{
  std::ostringstream s;
  s.precision (3);
  s << 100 * x << " %";
  return s.str ();
}
} // namespace

void
PoseRefinementOptions::validate () const
{
  auto positive = [] (double v, const char *name) {
    if (!(v > 0) || !std::isfinite (v))
      throw std::invalid_argument (std::string ("pose refinement: ") + name + " must be > 0");
  };
  positive (voxel_mm, "voxel_mm");
  positive (max_distance_mm, "max_distance_mm");
  positive (boundary_sigma_mm, "boundary_sigma_mm");
  positive (robust_scale_mm, "robust_scale_mm");
  positive (calibration_sigma_mm, "calibration_sigma_mm");
  positive (calibration_sigma_deg, "calibration_sigma_deg");
  auto automatic = [] (double v, const char *name) {
    if (!((v > 0 && std::isfinite (v)) || v == -1))
      throw std::invalid_argument (std::string ("pose refinement: ") + name + " must be > 0 or -1 (automatic)");
  };
  automatic (position_sigma_mm, "position_sigma_mm");
  automatic (rotation_sigma_deg, "rotation_sigma_deg");
  automatic (step_sigma_mm, "step_sigma_mm");
  automatic (step_sigma_deg, "step_sigma_deg");
  if (hole_radius < -1 || !(sigma >= 0))
    throw std::invalid_argument ("pose refinement: hole_radius must be >= -1 (automatic), sigma >= 0");
  if (rounds < 1 || icp_iterations < 1 || max_solver_iterations < 1 || max_points < 10)
    throw std::invalid_argument ("pose refinement: rounds, icp_iterations and max_solver_iterations must be >= 1, "
                                 "max_points >= 10");
  if (!(tolerance_mm >= 0) || !(min_improvement >= 0 && min_improvement < 1) ||
      !(min_total_improvement >= 0 && min_total_improvement < 1) || !(min_observability >= 0) ||
      !(min_observability_third >= 0))
    throw std::invalid_argument ("pose refinement: tolerance_mm >= 0, min_improvement and min_total_improvement in "
                                 "[0, 1), min_observability and min_observability_third >= 0");
}

/** The options with the automatic priors resolved from what the pose smoothing moved (MaskSequence::pose_smoothing). */
PoseRefinementOptions
resolvedPriors (PoseRefinementOptions o, const MaskSequence &ms)
{
  const PoseSmoothingStats *smoothing = nullptr;
  for (const auto &kv : ms.pose_smoothing)
    if (kv.first == "ProbeToTracker" || !smoothing)
      smoothing = &kv.second;
  const bool measured = smoothing && smoothing->frames > 0;
  if (o.position_sigma_mm == -1)
    o.position_sigma_mm = measured ? std::clamp (smoothing->rms_translation_mm / std::sqrt (3.0), 0.05, 3.0) : 1.0;
  if (o.rotation_sigma_deg == -1)
    o.rotation_sigma_deg = measured ? std::clamp (smoothing->rms_rotation_deg / std::sqrt (3.0), 0.02, 1.5) : 0.5;
  if (o.step_sigma_mm == -1)
    o.step_sigma_mm = 0.2 * o.position_sigma_mm;
  if (o.step_sigma_deg == -1)
    o.step_sigma_deg = 0.2 * o.rotation_sigma_deg;
  return o;
}

PoseRefinementResult
refineSweepPoses (const MaskSequence &ms, const PoseRefinementOptions &options, const std::function<bool ()> &keep_going)
{
  options.validate ();
  const PoseRefinementOptions o = resolvedPriors (options, ms);
  const auto start = std::chrono::steady_clock::now ();
  PoseRefinementResult res;
  res.position_sigma_mm = o.position_sigma_mm;
  res.rotation_sigma_deg = o.rotation_sigma_deg;
  res.step_sigma_mm = o.step_sigma_mm;
  res.step_sigma_deg = o.step_sigma_deg;
  auto done = [&] (const std::string &note) {
    res.note = note;
    res.seconds = std::chrono::duration<double> (std::chrono::steady_clock::now () - start).count ();
    return res;
  };
  const TrackedSequence &seq = ms.sequence;
  res.coherence = sweepDirection (seq, ms.mapper, 0.0).coherence;
  if (o.only_several_views && res.coherence >= 0.9)
  {
    std::ostringstream s;
    s.precision (3);
    s << "one sweep (its frames' normals agree to " << res.coherence << "; several views: below 0.9): its slow pose "
      << "errors bend the surface its own frames agree on, so refining it gains nothing measurable; left unchanged "
      << "(-refine_poses on to refine it anyway)";
    return done (s.str ());
  }
  const std::string jumps = trackingJumps (seq);
  if (!jumps.empty ())
    return done ("the sweep is not continuous: " + jumps);
  SweepPixels sweep = detail::sweepPixels (seq, ms.mapper, o.max_distance_mm, false, false);
  if (sweep.poses.empty ())
    throw std::invalid_argument ("pose refinement: no frame has usable transforms");
  if (sweep.boundary.empty ())
    throw std::invalid_argument ("pose refinement: the masks have no boundary (empty masks?)");
  res.frames = sweep.sequence_index;
  res.corrections.assign (sweep.poses.size (), Eigen::Matrix4d::Identity ());
  res.boundary_points = sweep.boundary.size ();
  if (sweep.poses.size () < 10)
    return done ("the sweep has " + std::to_string (sweep.poses.size ()) + " usable frames: too short to refine (10 at least)");
  detail::keepSeededSubset (sweep.boundary, o.max_points, o.seed);

  PoseFit fit (sweep, ms, o, res.coherence);
  pcl::PolygonMesh mesh = fit.surface ();
  auto dist = std::make_unique<PointToSurfaceDistance> (mesh);
  std::size_t inliers = 0;
  double j = fit.evaluate (*dist, inliers);
  res.residual_before_mm = res.residual_after_mm = j;
  res.observability_spectrum = fit.observabilitySpectrum ();
  res.observability = res.observability_spectrum[0];
  if (res.observability < o.min_observability)
  {
    std::ostringstream s;
    s << "the masks' boundaries constrain a rigid motion of the sweep only " << res.observability << " as well as the best "
      << "(limit " << o.min_observability << "): the surface is too featureless (a plane, a tube along the sweep) to "
      << "correct the poses against";
    return done (s.str ());
  }
  if (res.observability_spectrum[2] < o.min_observability_third)
  {
    std::ostringstream s;
    s.precision (3);
    s << "the masks' boundaries leave three rigid motions of the sweep nearly unseen (" << res.observability_spectrum[0]
      << ", " << res.observability_spectrum[1] << ", " << res.observability_spectrum[2] << " as well as the best; limit "
      << o.min_observability_third << " for the third): the surface is too featureless (a ball) to correct the poses "
      << "against";
    return done (s.str ());
  }
  for (int round = 0; round < o.rounds; ++round)
  {
    if (keep_going && !keep_going ())
    {
      res.interrupted = true;
      break;
    }
    PoseRefinementRound r;
    r.points = inliers;
    r.residual_mm = j;
    const std::vector<double> omega = fit.omega (), t = fit.translation ();
    const std::array<double, 3> wc = fit.calibrationRotation (), tc = fit.calibrationTranslation ();
    fit.fit (*dist);
    pcl::PolygonMesh trial = fit.surface ();
    auto trial_dist = std::make_unique<PointToSurfaceDistance> (trial);
    std::size_t trial_inliers = 0;
    const double tj = fit.evaluate (*trial_dist, trial_inliers);
    r.rms_corner_change_mm = rms (fit.cornerChange (omega, t, wc, tc));
    r.accepted = tj < j * (1 - o.min_improvement);
    if (r.accepted)
    {
      j = tj;
      inliers = trial_inliers;
      dist = std::move (trial_dist);
    }
    else
    {
      fit.omega () = omega;
      fit.translation () = t;
      fit.calibrationRotation () = wc;
      fit.calibrationTranslation () = tc;
      fit.mapCalibration ();
    }
    r.residual_after_mm = j;
    res.rounds.push_back (r);
    if (!r.accepted || r.rms_corner_change_mm < o.tolerance_mm)
      break;
  }
  res.residual_after_mm = j;
  if (!(j < res.residual_before_mm * (1 - o.min_total_improvement)))
    return done ("the corrected poses did not make the boundaries agree better (J " + std::to_string (res.residual_before_mm) +
                 " -> " + std::to_string (j) + " mm, less than " + percent (o.min_total_improvement) + "): left unchanged");
  res.refined = true;
  for (std::size_t f = 0; f < fit.frames (); ++f)
    res.corrections[f] = fit.correction (f);
  if (o.refine_calibration)
  {
    res.image_to_probe_correction = fit.calibration ();
    res.calibration_refined = true;
  }
  const std::vector<double> zero (3 * fit.frames (), 0.0);
  res.rms_corner_change_mm = rms (fit.cornerChange (zero, zero, {{0, 0, 0}}, {{0, 0, 0}}), &res.max_corner_change_mm);
  return done ("");
}

void
applyPoseCorrections (MaskSequence &ms, const PoseRefinementResult &r)
{
  if (r.frames.size () != r.corrections.size ())
    throw std::invalid_argument ("pose corrections: " + std::to_string (r.frames.size ()) + " frames but " +
                                 std::to_string (r.corrections.size ()) + " corrections");
  const bool reference = ms.mapper.getCoordinateFrame () == MaskToPointCloud::Frame::Reference;
  const Eigen::Matrix4d i2p = ms.mapper.getImageToProbe (), i2p_inverse = i2p.inverse ();
  for (std::size_t k = 0; k < r.frames.size (); ++k)
  {
    if (r.frames[k] >= ms.sequence.frames.size ())
      throw std::invalid_argument ("pose corrections: frame " + std::to_string (r.frames[k]) + " is not in the sequence");
    TrackedFrame &f = ms.sequence.frames[r.frames[k]];
    const Eigen::Matrix4d &c = r.corrections[k];
    // The calibration's correction D (probe frame) goes into each frame's transform, so that the sequence keeps its
    // ImageToProbe and Eq. 1 maps through D · ImageToProbe.
    const Eigen::Matrix4d &d = r.image_to_probe_correction;
    if (reference && f.validTransform ("ImageToReference"))
      f.transforms["ImageToReference"] = c * f.transforms["ImageToReference"] * i2p_inverse * d * i2p;
    else if (reference)
    {
      const Eigen::Matrix4d r2t = f.transforms.at ("ReferenceToTracker");
      f.transforms["ProbeToTracker"] = r2t * c * r2t.inverse () * f.transforms.at ("ProbeToTracker") * d;
    }
    else
      f.transforms["ProbeToTracker"] = c * f.transforms.at ("ProbeToTracker") * d;
  }
}

PoseError
poseErrorAgainst (const TrackedSequence &seq, const Eigen::Matrix4d &image_to_probe, const std::string &reference,
                  const std::string &pose)
{
  PoseError e;
  const Eigen::Vector2d corners[4] = {{0, 0}, {double (seq.width), 0}, {0, double (seq.height)},
                                      {double (seq.width), double (seq.height)}};
  double sum2 = 0, sum = 0;
  std::vector<Eigen::Vector3d> pa, pb;
  for (const auto &f : seq.frames)
  {
    const Eigen::Matrix4d *a = f.validTransform (pose), *b = f.validTransform (reference);
    if (!a || !b)
      continue;
    double s = 0;
    for (const auto &c : corners)
    {
      pa.push_back (imageToFrame (*a * image_to_probe, c));
      pb.push_back (imageToFrame (*b * image_to_probe, c));
      s += (pa.back () - pb.back ()).squaredNorm ();
    }
    const double frame_rms = std::sqrt (s / 4);
    sum2 += frame_rms * frame_rms;
    sum += frame_rms;
    e.max_corner_mm = std::max (e.max_corner_mm, frame_rms);
    ++e.frames;
  }
  if (e.frames)
  {
    e.rms_corner_mm = std::sqrt (sum2 / double (e.frames));
    e.mean_corner_mm = sum / double (e.frames);
    Eigen::Matrix3Xd ma (3, pa.size ()), mb (3, pb.size ());
    for (std::size_t i = 0; i < pa.size (); ++i)
    {
      ma.col (i) = pa[i];
      mb.col (i) = pb[i];
    }
    const Eigen::Matrix4d t = Eigen::umeyama (ma, mb, false);
    const Eigen::Matrix3Xd moved = (t.topLeftCorner<3, 3> () * ma).colwise () + t.topRightCorner<3, 1> ();
    e.nonrigid_rms_corner_mm = std::sqrt ((moved - mb).colwise ().squaredNorm ().mean ());
  }
  return e;
}
std::string
poseRefinementSummary (const PoseRefinementResult &r)
{
  std::ostringstream s;
  s.precision (4);
  if (r.frames.empty () || r.residual_before_mm == 0)  // stopped before any fit: the note's first clause says why
  {
    std::string why = r.note.empty () ? "stopped" : r.note.substr (0, r.note.find_first_of (":("));
    while (!why.empty () && why.back () == ' ')
      why.pop_back ();
    return "poses unchanged: " + why;
  }
  s << r.frames.size () << " frames, " << r.rounds.size () << (r.rounds.size () == 1 ? " round" : " rounds") << ", J "
    << r.residual_before_mm << " -> " << r.residual_after_mm << " mm";
  if (r.refined)
    s << ", image corners moved " << r.rms_corner_change_mm << " mm RMS (max " << r.max_corner_change_mm << ")";
  else
    s << ", poses unchanged";
  if (r.calibration_refined)
  {
    const Eigen::AngleAxisd aa (Eigen::Matrix3d (r.image_to_probe_correction.topLeftCorner<3, 3> ()));
    s << "; ImageToProbe corrected by " << r.image_to_probe_correction.topRightCorner<3, 1> ().norm () << " mm, "
      << aa.angle () * 180.0 / M_PI << " deg";
  }
  if (r.interrupted)
    s << " (stopped: the rounds so far kept)";
  return s.str ();
}

Json
poseRefinementJson (const PoseRefinementResult &r, const PoseError &before, const PoseError &after)
{
  Json j;
  j.set ("refined", r.refined).set ("note", r.note).set ("interrupted", r.interrupted).set ("frames", r.frames.size ());
  j.set ("boundary_points", r.boundary_points).set ("observability", r.observability).set ("coherence", r.coherence);
  Json spectrum;
  for (std::size_t k = 0; k < r.observability_spectrum.size (); ++k)
    spectrum.set (std::to_string (k + 1), r.observability_spectrum[k]);
  j.set ("observability_spectrum", spectrum);
  j.set ("residual_before_mm", r.residual_before_mm).set ("residual_after_mm", r.residual_after_mm);
  j.set ("rms_corner_change_mm", r.rms_corner_change_mm).set ("max_corner_change_mm", r.max_corner_change_mm);
  j.set ("seconds", r.seconds).set ("position_sigma_mm", r.position_sigma_mm).set ("rotation_sigma_deg", r.rotation_sigma_deg);
  j.set ("step_sigma_mm", r.step_sigma_mm).set ("step_sigma_deg", r.step_sigma_deg);
  j.set ("calibration_refined", r.calibration_refined);
  if (r.calibration_refined)
  {
    // D: the refined ImageToProbe is D · ImageToProbe (row-major 4 × 4), and its size.
    Json c;
    const Eigen::Matrix4d &d = r.image_to_probe_correction;
    const Eigen::AngleAxisd aa (Eigen::Matrix3d (d.topLeftCorner<3, 3> ()));
    std::ostringstream m;
    m.precision (10);
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        m << (a || b ? " " : "") << d (a, b);
    c.set ("matrix", m.str ()).set ("translation_mm", d.topRightCorner<3, 1> ().norm ());
    c.set ("rotation_deg", aa.angle () * 180.0 / M_PI);
    j.set ("image_to_probe_correction", c);
  }
  Json rounds;  // keyed "1", "2", … as the self-calibration's
  for (std::size_t i = 0; i < r.rounds.size (); ++i)
  {
    const auto &k = r.rounds[i];
    Json o;
    o.set ("points", k.points).set ("residual_mm", k.residual_mm).set ("residual_after_mm", k.residual_after_mm);
    o.set ("accepted", k.accepted).set ("rms_corner_change_mm", k.rms_corner_change_mm);
    rounds.set (std::to_string (i + 1), o);
  }
  j.set ("rounds", rounds);
  auto error = [] (const PoseError &e) {
    Json o;
    o.set ("frames", e.frames).set ("rms_corner_mm", e.rms_corner_mm).set ("mean_corner_mm", e.mean_corner_mm);
    o.set ("max_corner_mm", e.max_corner_mm).set ("nonrigid_rms_corner_mm", e.nonrigid_rms_corner_mm);
    return o;
  };
  if (before.frames > 0 && after.frames > 0)
    j.set ("pose_error_before", error (before)).set ("pose_error_after", error (after));
  return j;
}
} // namespace pcl_neural_sdf
