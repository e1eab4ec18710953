/*
 * pcl_neural_sdf — neural implicit surface reconstruction for freehand 3D ultrasound.
 * BSD-3-Clause.
 */
#pragma once

#include <pcl_neural_sdf/calibration/nwire_calibration.h>
#include <pcl_neural_sdf/io/tracked_points_csv.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pcl_neural_sdf
{
struct TargetCalibrationOptions
{
  double robust_scale_mm = 1.0;  ///< Huber loss scale (<= 0: least squares)
  int max_iterations = 200;
  std::size_t min_frames = 6;
};

/** The result of a point-target or plane calibration: 11 unknowns, ImageToProbe (8) + the target (3). */
struct TargetCalibrationResult
{
  ImageToProbeParameters initial, refined;
  Eigen::Matrix4d image_to_probe = Eigen::Matrix4d::Identity ();
  Eigen::Vector3d target = Eigen::Vector3d::Zero ();  ///< point: its position; plane: unit normal
  double plane_offset = 0;                             ///< plane: n·x = offset (Reference frame, mm)
  double mean_mm = 0, rms_mm = 0, max_mm = 0;          ///< point: 3D distance to the target; plane: to the plane
  std::size_t points = 0;
  std::vector<double> parameter_stddev;                ///< rad ×3, mm ×3, mm/px ×2, then the target's 3
  bool poorly_conditioned = false;
  std::string conditioning_note;
  std::string ceres_summary;
};

/** Point-target (cross-wire or stylus tip) calibration: a target fixed in the Reference frame, one dot per frame.
  * A linear start (ProbeToReference·A·(u, v, 1) = X is linear in A and X), then Ceres over rotation, translation,
  * two scales and X with a Huber loss. Throws std::invalid_argument on too few frames or a degenerate start. */
TargetCalibrationResult calibratePointTarget (const std::vector<TrackedImagePoints> &frames,
                                              const TargetCalibrationOptions &options = {});

/** Single-wall (plane) calibration: the wall's line segmented in each frame; Ceres over ImageToProbe (8) and the
  * plane (unit normal + offset, 3 degrees of freedom) from an initial ImageToProbe (the problem has no linear
  * start; e.g. a previous calibration or the probe's nominal geometry). */
TargetCalibrationResult calibratePlane (const std::vector<TrackedImagePoints> &frames, const ImageToProbeParameters &initial,
                                        const TargetCalibrationOptions &options = {});

} // namespace pcl_neural_sdf
