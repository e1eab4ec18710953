#pragma once

#include <pcl_neural_sdf/freehand/mask_to_points.h>
#include <pcl_neural_sdf/freehand/pose_smoothing.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>

#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** How the masks of a tracked sequence become 3D points (Eq. 1): where the calibration comes from, the output frame,
  * the frame interval and which pixels are the object. What pcl_us_reconstruct, pcl_iso_surface, pcl_contour_overlap
  * and pcl_us_calibrate -mode self take as -config, -frame, -skip, -clip, -fan and -labels. */
struct MaskSequenceOptions
{
  std::string config_file;  ///< PLUS device-set config holding Image→Probe; empty: the sequence's ImageToProbe field
  MaskToPointCloud::Frame frame = MaskToPointCloud::Frame::Tracker;
  int frame_interval = 1;   ///< use every n-th frame
  std::vector<int> clip;    ///< x0, y0, w, h: only pixels in this rectangle; empty: the whole image
  std::vector<double> fan;  ///< apex x, y, r_min, r_max (pixels), a_min, a_max (degrees from +y); empty: none
  std::vector<int> labels;  ///< mask values that are the object; empty: any non-zero value
  /** Pixels >= this are the object (1–255; 0 = off): for masks saved as soft probabilities or intensities. The
    * risk: on a B-mode image a threshold selects bright tissue and speckle, not an organ (docs/method.md). */
  int threshold = 0;
  /** Savitzky–Golay smoothing of the poses Eq. 1 uses (smoothTrackedPoses), over this many valid frames each side;
    * 0 = off (the poses as tracked), -1 (the default) = the windows leave-one-out cross-validation picks per
    * sequence, one for the translation and one for the rotation (choosePoseSmoothing; docs/method.md, "Tracking
    * jitter"). */
  int pose_smoothing = -1;

  /** Throws std::invalid_argument naming the setting and what it must be. */
  void validate () const;
};

/** A tracked sequence with the mapper its options and calibration give. */
struct MaskSequence
{
  TrackedSequence sequence;
  MaskToPointCloud mapper;
  std::string source;              ///< the sequence's file (or the name given)
  std::string calibration_source;  ///< the file the ImageToProbe came from (the config, or the sequence)
  std::vector<std::string> warnings;  ///< tracking jumps of the poses Eq. 1 uses ("<source>: …")
  /** Per pose Eq. 1 uses (ProbeToTracker, ReferenceToTracker), what the pose smoothing moved; empty when off. */
  std::vector<std::pair<std::string, PoseSmoothingStats>> pose_smoothing;
};

/** Plausible ultrasound calibrations: a pixel of kMinPixelMm to kMaxPixelMm, an image within kMaxImageReachMm of
  * the probe. A transform written the other way round (Probe→Image read as Image→Probe) gives pixels of several mm and
  * an image metres wide; it built a grid of gigabytes and a mesh 400 mm away before it was refused. */
constexpr double kMinPixelMm = 0.005, kMaxPixelMm = 5.0, kMaxImageReachMm = 1000.0;

/** Throws std::runtime_error "<source>: …" when `image_to_probe` (rotation × pixel scales) has a pixel size outside
  * [kMinPixelMm, kMaxPixelMm] or puts a corner of the width × height image farther than kMaxImageReachMm from the
  * probe. makeMaskSequence calls it before any point is mapped. */
void checkPlausibleCalibration (const Eigen::Matrix4d &image_to_probe, int width, int height, const std::string &source);

/** One line for the loading phase: "N frames WxH" plus, with pose smoothing, how far it moved the poses. */
std::string describeMaskSequence (const MaskSequence &sequence);

/** The mapper of `sequence` per `options`: Image→Probe from options.config_file, else from the first frame's
  * ImageToProbe field; checked to be rotation × pixel scales. Throws std::runtime_error naming the file, also when
  * the frames hold more than kMaxMaskGreyLevels grey levels and neither labels nor a threshold says which pixels are
  * the object (an intensity image read as a mask would give the box of the imaged volume). */
MaskSequence makeMaskSequence (TrackedSequence sequence, const std::string &source, const MaskSequenceOptions &options);

/** readTrackedSequence (path), then makeMaskSequence. Throws std::runtime_error naming the file. */
MaskSequence loadMaskSequence (const std::string &path, const MaskSequenceOptions &options);
} // namespace pcl_neural_sdf
