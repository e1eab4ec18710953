/*
 * pcl_neural_sdf — neural implicit surface reconstruction for freehand 3D ultrasound.
 * The reports of the calibrations (what pcl_us_calibrate prints and writes with -json), for C++ users who run them
 * from their own code and want the same record.
 */
#pragma once

#include <pcl_neural_sdf/calibration/nwire_calibration.h>
#include <pcl_neural_sdf/calibration/self_calibration.h>
#include <pcl_neural_sdf/calibration/target_calibration.h>
#include <pcl_neural_sdf/io/fcal_results.h>
#include <pcl_neural_sdf/io/json_writer.h>

#include <Eigen/Core>

#include <string>

namespace pcl_neural_sdf
{
/** Four lines of four numbers (9 significant digits), each indented by three spaces. */
std::string matrixText (const Eigen::Matrix4d &m);
/** Keys "00" … "33": row, column. */
Json matrixJson (const Eigen::Matrix4d &m);

/** N-wire: the cross-validation table (each candidate's held-out error in mm, the chosen one marked, and why), the
  * ImageToProbe matrix (mm per pixel, image → probe frame), the 3D reprojection errors of the calibration and
  * validation frames (mm; PLUS's trimmed mean, mean ± sd, max, dots to wires), PLUS's own result when the file has it
  * (image corners within … mm of its matrix), the parameters' standard deviations, the 2D mean error per wire (px) and
  * the outlier count. Warnings are not part of it (r.warnings, r.conditioning_note). */
std::string nwireReportText (const NWireCalibrationResult &r, const NWireData &data, const NWireCalibrationOptions &o);
/** The same as JSON (keys of pcl_us_calibrate -json: mode, image_to_probe, calibration, validation, parameter_stddev,
  * …, plus_* when the file has PLUS's result). */
Json nwireReportJson (const NWireCalibrationResult &r, const NWireData &data, const NWireCalibrationOptions &o);

/** Point target (`point`) or single wall (`plane`, mode names as the tool's -mode): what was minimised, the matrix, the
  * target (point in the Reference frame, mm) or the wall (unit normal, offset mm), the residual (mean, rms, max, mm). */
std::string targetReportText (const std::string &mode, const TargetCalibrationResult &r, const TargetCalibrationOptions &o);
Json targetReportJson (const std::string &mode, const TargetCalibrationResult &r);

/** Self-consistency of a sweep: the rounds (J before/after, step, corner and rotation change), the initial matrix (from
  * `calibration_source`), the refined one, the change (mm, degrees), J before → after (mm), the temporal offset when
  * estimated (s), the orientation spread (degrees). */
std::string selfReportText (const SelfCalibrationResult &r, const SelfCalibrationOptions &o,
                            const std::string &calibration_source);
/** The same as JSON; `sequence` is the path recorded under "sequence". */
Json selfReportJson (const SelfCalibrationResult &r, const SelfCalibrationOptions &o, const std::string &sequence);

} // namespace pcl_neural_sdf
