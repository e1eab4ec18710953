/*
 * pcl_neural_sdf — neural implicit surface reconstruction for freehand 3D ultrasound.
 * BSD-3-Clause.
 */
#pragma once

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** One wire of an N-wire phantom, in the Phantom frame (mm). */
struct NWire
{
  std::string name;
  Eigen::Vector3d front, back;
};

/** An "N": two parallel wires (first, third) and the diagonal between them (second). */
struct NWirePattern
{
  std::array<NWire, 3> wires;
};

/** One tracked frame: the segmented dots (pixels, one per wire, pattern by pattern) and the poses. */
struct NWireFrame
{
  std::vector<Eigen::Vector2d> dots;        ///< 3 per pattern, in the patterns' wire order
  Eigen::Matrix4d probe_to_tracker = Eigen::Matrix4d::Identity ();
  Eigen::Matrix4d reference_to_tracker = Eigen::Matrix4d::Identity ();
};

/** What N-wire calibration needs, as PLUS fCal stores it: a results XML (segmented frames) + the device-set
  * config (phantom wires, PhantomToReference). */
struct NWireData
{
  std::vector<NWirePattern> patterns;
  Eigen::Matrix4d phantom_to_reference = Eigen::Matrix4d::Identity ();
  std::vector<NWireFrame> calibration, validation;
  Eigen::Vector2i image_size = Eigen::Vector2i::Zero ();  ///< FrameSize of the tracked frames (0 if absent)
  /** PLUS's own result, when the results file has one (else identity and negative errors). */
  Eigen::Matrix4d plus_image_to_probe = Eigen::Matrix4d::Identity ();
  double plus_calibration_mean_mm = -1, plus_validation_mean_mm = -1;
};

/** Reads an fCal results XML (<ProbeCalibrationResult>: <CalibrationData>/<ValidationData> frames with
  * <SegmentedPoints> and <TrackedFrame> poses) and a PLUS config (<PhantomDefinition> NWire patterns, Phantom→
  * Reference). Frames whose segmentation or poses are missing or not OK are skipped. Throws std::runtime_error
  * naming the file and the problem. */
NWireData readFcalNWireData (const std::string &results_xml, const std::string &config_xml);

/** The middle (diagonal) wire's point in the Phantom frame from the three dots of one pattern, by similar
  * triangles: its offset across the two parallel wires is ‖a−b‖/‖a−c‖ of their spacing (SPEC §7). */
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

/** Errors of a calibration on a set of frames. */
struct CalibrationErrors
{
  std::size_t points = 0;
  double mean_mm = 0, stddev_mm = 0, max_mm = 0;
  double trimmed_mean_mm = 0;  ///< PLUS's CalibrationMeanMm / ValidationMeanMm: mean over the best 95 %
  std::vector<double> errors_mm;
  /** Per wire (all 9 wires): mean signed 2D error segmented − wire/plane intersection, pixels (x, y). */
  std::vector<Eigen::Vector2d> wire_mean_px;
  std::vector<std::string> wire_names;
};

struct NWireCalibrationOptions
{
  /** Huber loss scale on the 3D middle-wire residual (<= 0: plain least squares). On the fCal 2.0 data 1 mm is
    * the best balance of calibration and validation error (smaller fits calibration better, validation worse). */
  double robust_scale_mm = 1.0;
  /** Estimate the shear too (9 parameters, a general affine image→probe map, as PLUS's result): on the fCal 2.0 data
    * its axes are 0.33° from perpendicular and the 8-parameter model is 0.001 mm worse on both sets. */
  bool estimate_shear = true;
  /** After the first solve, the worst fraction of points is left out and the problem solved again (least trimmed).
    * 0 = off (the default: on the fCal data it lowers the calibration error and raises the validation error). */
  double trim_fraction = 0.0;
  int max_iterations = 200;
  double outlier_mm = 2.0;        ///< points with a final 3D error above this are reported as outliers
  std::size_t min_frames = 4;
};

struct NWireCalibrationResult
{
  ImageToProbeParameters initial, refined;      ///< linear least-squares start, Ceres result
  Eigen::Matrix4d image_to_probe = Eigen::Matrix4d::Identity ();
  CalibrationErrors calibration, validation;
  /** Standard deviations of the parameters (rad ×3, mm ×3, mm/px ×2, and the shear's in mm/px when estimated) from
    * ceres::Covariance, scaled by the residual variance; empty when the covariance is rank deficient. */
  std::vector<double> parameter_stddev;
  bool poorly_conditioned = false;
  std::string conditioning_note;                 ///< why, when poorly conditioned
  std::vector<std::pair<std::size_t, double>> outliers;  ///< (calibration point index, error mm)
  int ceres_iterations = 0;
  std::string ceres_summary;
};

/** N-wire calibration (SPEC §7): a linear estimate of ImageToProbe from every middle-wire point, then Ceres over
  * rotation, translation and two pixel scales minimising the 3D middle-wire residual
  * ImageToProbe·(u, v, 0, 1) − ProbeToTracker⁻¹·ReferenceToTracker·PhantomToReference·P with a Huber loss, then
  * once more without the worst trim_fraction of points.
  * Throws std::invalid_argument on too few frames or a degenerate set of poses. */
NWireCalibrationResult calibrateNWire (const NWireData &data, const NWireCalibrationOptions &options = {});

/** The 3D middle-wire errors (and 2D per-wire errors) of a given ImageToProbe on frames. */
CalibrationErrors nwireErrors (const NWireData &data, const std::vector<NWireFrame> &frames, const Eigen::Matrix4d &image_to_probe);

} // namespace pcl_neural_sdf
