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

/** A PLUS tracked sequence: frames of equal size plus sequence-level fields. */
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

/** 16 numbers, row-major, as PLUS writes a matrix (in sequence fields, configs and fCal results). Throws
  * std::runtime_error naming `path` and `field` on fewer numbers, a non-number or a non-finite value. */
Eigen::Matrix4d parsePlusMatrix (const std::string &text, const std::string &path, const std::string &field);

/** Checks that the 3×3 part of `m` is a rotation (orthonormal columns, det +1) within `tol`, and the last row is
  * 0 0 0 1. With `allow_scale`, columns may have any positive lengths (ImageToProbe holds the pixel spacing) but
  * must stay orthogonal. */
bool isRigid (const Eigen::Matrix4d &m, bool allow_scale = false, double tol = 1e-3);
} // namespace pcl_neural_sdf
