#pragma once

#include <Eigen/Core>

#include <array>
#include <limits>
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
  double timestamp = std::numeric_limits<double>::quiet_NaN ();  ///< s (the TrackedFrame's Timestamp; NaN if absent)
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
} // namespace pcl_neural_sdf
