#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** One frame of a tracked ultrasound sequence: a W×H 8-bit image (a mask or label map) and its tracking data. */
struct TrackedFrame
{
  std::vector<std::uint8_t> pixels;                ///< row-major, W×H, first pixel in memory first
  std::map<std::string, Eigen::Matrix4d> transforms;  ///< e.g. "ProbeToTracker" (without the "Transform" suffix)
  std::map<std::string, bool> transform_ok;        ///< the TransformStatus of each (OK ⇒ true)
  double timestamp = 0;
  bool image_ok = true;
  std::map<std::string, std::string> fields;       ///< other per-frame fields, kept verbatim

  /** The transform `name` ("ProbeToTracker"), or nullptr when missing or its status is not OK. */
  const Eigen::Matrix4d *validTransform (const std::string &name) const;
};

/** A PLUS tracked sequence (SPEC §5): frames of equal size plus sequence-level fields. */
struct TrackedSequence
{
  int width = 0, height = 0;
  /** UltrasoundImageOrientation: 1st letter how columns run (M: from the probe's marked side, U: from the
    * unmarked side), 2nd how rows run (F: away from the transducer, N: towards it), an optional 3rd the frame order
    * (A/D). readTrackedSequence converts the pixels to MF, as PLUS does before applying ImageToProbe, and keeps the
    * file's value in fields["FileUltrasoundImageOrientation"]. */
  std::string orientation = "MF";
  std::vector<TrackedFrame> frames;
  std::map<std::string, std::string> fields;       ///< other header fields, kept verbatim

  /** Throws std::runtime_error naming the problem: sizes, pixel counts, non-rigid or non-finite transforms. */
  void validate () const;
};

/** Tracking that a hand cannot do: the valid poses `name` of consecutive frames more than `max_jump_mm` apart at more
  * than `max_speed_mm_s` (timestamps; without them, the jump alone). Empty when there is none; else one line naming
  * the first frame pairs, the count and the likely cause, for the tools to print as a warning. (Translations beyond
  * any tracker's range, 100 m, are an error of validate ().) */
std::string trackingJumps (const TrackedSequence &sequence, const std::string &name = "ProbeToTracker",
                           double max_jump_mm = 200, double max_speed_mm_s = 2000);

/** Flips the pixels of every frame so the sequence is in `target` orientation ("MF", "UF", "MN", "UN"; a third letter
  * is ignored). Throws std::runtime_error on an orientation it does not know. */
void reorient (TrackedSequence &sequence, const std::string &target);

/** Reads .mha/.igs.mha/.seq.mha (MetaImage) or .nrrd/.igs.nrrd/.seq.nrrd (NRRD), raw or zlib/gzip compressed; the
  * frames come out in MF orientation (see TrackedSequence::orientation).
  * Throws std::runtime_error("<path>: <problem>") on any inconsistency: truncated data, a wrong
  * CompressedDataSize, an element type other than MET_UCHAR/uint8, a malformed transform. */
TrackedSequence readTrackedSequence (const std::string &path);

/** Writes the format the extension names (.mha or .nrrd), compressed or not. Writes to a temporary name, then
  * renames. Throws std::runtime_error on failure. */
void writeTrackedSequence (const std::string &path, const TrackedSequence &sequence, bool compress = true);

/** A transform From→To from a PLUS device-set config (<CoordinateDefinitions><Transform From=… To=… Matrix=…>).
  * Throws std::runtime_error naming the file when it is unreadable or lacks the transform. */
Eigen::Matrix4d readConfigTransform (const std::string &config_path, const std::string &from, const std::string &to,
                                     double *error = nullptr);

/** Eq. 1 for one image point: pixel (x = column, y = row) → the frame that `image_to_frame` maps into (mm). */
inline Eigen::Vector3d
imageToFrame (const Eigen::Matrix4d &image_to_frame, const Eigen::Vector2d &pixel)
{
  return (image_to_frame * Eigen::Vector4d (pixel.x (), pixel.y (), 0, 1)).head<3> ();
}

/** 16 numbers, row-major, as PLUS writes a matrix (in sequence fields, configs and fCal results). Throws
  * std::runtime_error naming `path` and `field` on fewer numbers, a non-number or a non-finite value. */
Eigen::Matrix4d parsePlusMatrix (const std::string &text, const std::string &path, const std::string &field);

/** Writes a minimal PLUS device-set config holding the given transforms ("From", "To", matrix), each with its
  * Error attribute (mm; 0 where `errors` has no entry). Atomic (temporary name, then rename). */
void writeConfig (const std::string &path, const std::vector<std::pair<std::pair<std::string, std::string>, Eigen::Matrix4d>> &transforms,
                  const std::vector<double> &errors = {});

/** A folder of PNG masks plus a CSV of poses, for users without PLUS. poses.csv has a header line and one line per
  * frame: `file,timestamp,m00,m01,…,m33` (ProbeToTracker row-major, 16 numbers); the PNGs are 8-bit grey. */
TrackedSequence readPngFolder (const std::string &folder);

/** Writes frame_0000.png … and poses.csv (ProbeToTracker of each frame) into an existing folder. */
void writePngFolder (const std::string &folder, const TrackedSequence &sequence);

/** Checks that the 3×3 part of `m` is a rotation (orthonormal columns, det +1) within `tol`, and the last row is
  * 0 0 0 1. With `allow_scale`, columns may have any positive lengths (ImageToProbe holds the pixel spacing) but
  * must stay orthogonal. */
bool isRigid (const Eigen::Matrix4d &m, bool allow_scale = false, double tol = 1e-3);

} // namespace pcl_neural_sdf
