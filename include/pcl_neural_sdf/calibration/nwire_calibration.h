/*
 * pcl_neural_sdf — neural implicit surface reconstruction for freehand 3D ultrasound.
 * BSD-3-Clause.
 */
#pragma once

#include <pcl_neural_sdf/io/fcal_results.h>

#include <Eigen/Core>

#include <array>
#include <limits>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** The middle (diagonal) wire's point in the Phantom frame from the three dots of one pattern, by similar
  * triangles: its offset across the two parallel wires is ‖a−b‖/‖a−c‖ of their spacing. */
Eigen::Vector3d middleWirePoint (const NWirePattern &pattern, const Eigen::Vector2d &a, const Eigen::Vector2d &b,
                                 const Eigen::Vector2d &c);

/** ImageToProbe as 8 parameters — rotation (angle-axis), translation (mm), pixel scales (mm/pixel) — plus an
  * optional shear k (mm/pixel of image y along image x: non-perpendicular image axes, which PLUS's matrices have). */
struct ImageToProbeParameters
{
  Eigen::Vector3d angle_axis = Eigen::Vector3d::Zero ();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero ();
  Eigen::Vector2d scale = Eigen::Vector2d::Ones ();
  double shear = 0;
  /** [R·[[sx, k, 0], [0, sy, 0], [0, 0, (sx+sy)/2]] | t]: the image z axis gets the mean scale (invertible). */
  Eigen::Matrix4d matrix () const;
  /** Parameters of a matrix's first two columns: with_shear, exactly (Gram–Schmidt); without, the closest
    * rotation (SVD of the normalised columns) and the column norms. */
  static ImageToProbeParameters fromMatrix (const Eigen::Matrix4d &m, bool with_shear = false);
};

/** How far apart two ImageToProbe matrices put the image: the largest distance (mm) between their images of the
  * corners (0, 0), (u_max, 0), (0, v_max), (u_max, v_max). */
double imageCornerDistance (const Eigen::Matrix4d &a, const Eigen::Matrix4d &b, double u_max, double v_max);

/** Each segmented dot's distance (mm) to its own wire, all three wires of every N, in the order of `frame.dots`: the
  * dot through Image→Probe→Reference (the frame's poses) against the wire line PhantomToReference·(front, back). */
std::vector<double> wireLineDistances (const NWireData &data, const NWireFrame &frame, const Eigen::Matrix4d &image_to_probe);

/** Errors of a calibration on a set of frames. */
struct CalibrationErrors
{
  std::size_t points = 0;
  double mean_mm = 0, stddev_mm = 0, max_mm = 0;
  double trimmed_mean_mm = 0;  ///< PLUS's CalibrationMeanMm / ValidationMeanMm: mean over the best 95 %
  std::vector<double> errors_mm;  ///< the 3D middle-wire error of each (frame, N), frame by frame
  double wire_line_mean_mm = 0;   ///< mean distance of every dot (all wires) to its wire line, mm
  /** Per wire (all 9 wires): mean signed 2D error segmented − wire/plane intersection, pixels (x, y). */
  std::vector<Eigen::Vector2d> wire_mean_px;
  std::vector<std::string> wire_names;
};

/** Which residual the fit minimises. */
enum class NWireResidual
{
  automatic,    ///< chosen by cross-validation
  middle_wire,  ///< PLUS's: the 3D distance of the middle wire's point (similar triangles) to the imaged point
  wire_lines    ///< every dot's distance to its own wire line (3 per N; point-to-line)
};

/** Whether ImageToProbe has a shear (9 parameters) or not (8). */
enum class NWireShear
{
  automatic,  ///< chosen by cross-validation
  without,
  with
};

/** One setting of the fit: the loss, the parameterisation and the residual. */
struct NWireModel
{
  double robust_scale_mm = 1.0;  ///< Huber loss scale of each residual, mm; 0 = least squares
  bool shear = true;             ///< 9 parameters (rotation, translation, 2 scales, shear) instead of 8
  NWireResidual residual = NWireResidual::middle_wire;
  /** e.g. "Huber 1 mm, 9 parameters, middle wire". */
  std::string label () const;
};

/** The cross-validated error of one candidate setting. */
struct NWireCandidate
{
  NWireModel model;
  double cv_mm = std::numeric_limits<double>::quiet_NaN ();       ///< PLUS's measure over every held-out point
  double cv_mean_mm = std::numeric_limits<double>::quiet_NaN ();  ///< plain mean over every held-out point
  std::vector<double> fold_cv_mm;  ///< PLUS's measure on each held-out fold
  /** Standard error of the per-fold differences from the best candidate (0 for the best itself). */
  double standard_error_mm = 0;
  std::string failure;                                            ///< why a fold's fit failed (then cv is NaN)
};

/** How the setting was chosen: k-fold cross-validation over the calibration frames. */
struct NWireModelSelection
{
  int folds = 0;                  ///< 0: not cross-validated (every choice explicit and -folds 0)
  std::vector<int> frame_fold;    ///< the fold of each calibration frame (a frame's points are never split)
  std::vector<NWireCandidate> candidates;
  std::size_t chosen = 0;         ///< index into candidates
  std::string reason;             ///< one sentence: what was chosen and why
};

struct NWireCalibrationOptions
{
  /** Huber loss scale on each residual, mm; 0 = least squares; < 0 (the default) = chosen by cross-validation among
    * robust_candidates_mm. A default tuned on one data set does not carry over to another (docs/method.md). */
  double robust_scale_mm = -1;
  std::vector<double> robust_candidates_mm{0.0, 0.5, 1.0, 2.0};
  NWireShear shear = NWireShear::automatic;
  NWireResidual residual = NWireResidual::automatic;
  /** k of the k-fold cross-validation over calibration frames, contiguous in time (>= 2; 0 allowed only when nothing
    * is automatic). */
  int folds = 5;
  /** The simplest candidate (the middle-wire residual before the wire lines, 8 parameters before 9, least squares
    * before Huber) whose CV error is within one standard error of the paired per-fold differences of the best, or
    * within this fraction of it, is chosen (the one-standard-error rule: smaller differences are noise); never one
    * more than 1 % worse than least squares. */
  double selection_tolerance = 0.005;
  /** After the first solve, the worst fraction of (frame, N) observations is left out and the problem solved again.
    * 0 = off (the default: on the fCal data it lowers the calibration error and raises the validation error). */
  double trim_fraction = 0.0;
  /** Estimate the tracker's latency too: every pose is taken at its timestamp + dt, moved along its least-squares
    * velocity over ±velocity_window frames. Needs timestamps (fCal's TrackedFrame has them). */
  bool estimate_time_offset = false;
  int velocity_window = 2;
  int max_iterations = 200;
  double outlier_mm = 2.0;        ///< points with a final 3D error above this are reported as outliers
  std::size_t min_frames = 4;
  /** Diagnostics: warn when validation's PLUS measure exceeds calibration's by more than this factor, or when a
    * wire's mean 2D offset moves by more than wire_shift_warning_px between calibration and validation frames. */
  double validation_ratio_warning = 1.15;
  double wire_shift_warning_px = 3.0;
};

struct NWireCalibrationResult
{
  ImageToProbeParameters initial, refined;      ///< linear least-squares start, Ceres result
  Eigen::Matrix4d image_to_probe = Eigen::Matrix4d::Identity ();
  NWireModel model;                              ///< the setting of the final fit (chosen or given)
  NWireModelSelection selection;
  double cross_validated_mm = std::numeric_limits<double>::quiet_NaN ();  ///< the chosen setting's CV error
  double time_offset_s = 0;                      ///< estimated latency (0 unless estimate_time_offset)
  CalibrationErrors calibration, validation;
  /** Standard deviations of the parameters (rad ×3, mm ×3, mm/px ×2, the shear's in mm/px when estimated, the time
    * offset's in s when estimated) from ceres::Covariance, scaled by the residual variance; empty when rank deficient. */
  std::vector<double> parameter_stddev;
  bool poorly_conditioned = false;
  std::string conditioning_note;                 ///< why, when poorly conditioned
  std::vector<std::pair<std::size_t, double>> outliers;  ///< (calibration point index, error mm)
  /** Validation disagreeing with calibration (error ratio, per-wire 2D shift), each one line with the likely cause. */
  std::vector<std::string> warnings;
  int ceres_iterations = 0;
  std::string ceres_summary;
};

/** The fold (0 … folds−1) of each of `frames` frames, in their order (time order, as fCal writes them): contiguous
  * runs whose sizes differ by at most one. Contiguous, not random: consecutive frames are nearly the same pose, so a
  * frame held out beside its neighbours in training is not held out at all (random folds measured optimistic on the
  * fCal 2.0 data and chose a loss that lost on its validation frames; docs/method.md). Throws std::invalid_argument
  * when folds < 2 or frames < folds. */
std::vector<int> frameFolds (std::size_t frames, int folds);

/** N-wire calibration. Every setting left automatic in `options` (loss, shear, residual) is chosen by
  * k-fold cross-validation over the calibration frames (each candidate fitted on k−1 folds and scored by PLUS's
  * measure over all held-out points; the simplest within one standard error of the best); then the chosen setting is fitted on all calibration frames: a linear estimate of
  * ImageToProbe from every middle-wire point, then Ceres over rotation, translation, two pixel scales (and the shear,
  * and the time offset, when asked) minimising the residual, and once more without the worst trim_fraction.
  * Errors are reported on PLUS's measure (the middle-wire point in the Probe frame). Throws std::invalid_argument on
  * too few frames, a degenerate set of poses, or a time offset asked for frames without timestamps. */
NWireCalibrationResult calibrateNWire (const NWireData &data, const NWireCalibrationOptions &options = {});

/** The 3D middle-wire errors (and 2D per-wire errors, dot-to-wire distances) of a given ImageToProbe on frames; with
  * a time offset every pose is moved along its velocity (frames in time order, as read). */
CalibrationErrors nwireErrors (const NWireData &data, const std::vector<NWireFrame> &frames, const Eigen::Matrix4d &image_to_probe,
                               double time_offset_s = 0, int velocity_window = 2);

} // namespace pcl_neural_sdf
