#include <pcl_neural_sdf/calibration/calibration_report.h>

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <sstream>

namespace pcl_neural_sdf
{
namespace
{
/** printf into a growing report. */
void
appendf (std::string &out, const char *format, ...)
{
  va_list args, again;
  va_start (args, format);
  va_copy (again, args);
  const int n = std::vsnprintf (nullptr, 0, format, args);
  va_end (args);
  if (n > 0)
  {
    std::string piece (std::size_t (n) + 1, '\0');
    std::vsnprintf (&piece[0], piece.size (), format, again);
    piece.resize (std::size_t (n));
    out += piece;
  }
  va_end (again);
}

Json
errorsJson (const CalibrationErrors &e)
{
  Json j;
  j.set ("points", e.points)
      .set ("plus_mean_mm", e.trimmed_mean_mm)
      .set ("mean_mm", e.mean_mm)
      .set ("stddev_mm", e.stddev_mm)
      .set ("max_mm", e.max_mm);
  Json wires;
  for (std::size_t i = 0; i < e.wire_names.size (); ++i)
  {
    std::ostringstream v;
    v << e.wire_mean_px[i].x () << " " << e.wire_mean_px[i].y ();
    wires.set (e.wire_names[i], v.str ());
  }
  j.set ("wire_mean_error_px", wires);
  return j;
}

void
appendSelection (std::string &out, const NWireModelSelection &sel)
{
  if (sel.folds == 0)
  {
    appendf (out, "Setting: %s\n", sel.reason.c_str ());
    return;
  }
  appendf (out, "Cross-validation, %d folds of consecutive frames (held-out error: PLUS measure, mean of all), mm:\n",
           sel.folds);
  for (std::size_t i = 0; i < sel.candidates.size (); ++i)
  {
    const auto &c = sel.candidates[i];
    if (!c.failure.empty ())
      appendf (out, "    %-44s failed: %s\n", c.model.label ().c_str (), c.failure.c_str ());
    else
      appendf (out, "  %s %-44s %.4f   %.4f mm\n", i == sel.chosen ? "*" : " ", c.model.label ().c_str (), c.cv_mm,
               c.cv_mean_mm);
  }
  appendf (out, "Choice: %s\n", sel.reason.c_str ());
}

Json
selectionJson (const NWireModelSelection &sel)
{
  Json j, candidates;
  for (const auto &c : sel.candidates)
  {
    Json cj;
    cj.set ("robust_scale_mm", c.model.robust_scale_mm).set ("shear", c.model.shear);
    cj.set ("residual", c.model.residual == NWireResidual::wire_lines ? "lines" : "middle");
    if (c.failure.empty ())
      cj.set ("cv_mm", c.cv_mm).set ("cv_mean_mm", c.cv_mean_mm);
    else
      cj.set ("failure", c.failure);
    candidates.set (c.model.label (), cj);
  }
  j.set ("folds", sel.folds).set ("chosen", sel.candidates[sel.chosen].model.label ()).set ("reason", sel.reason);
  j.set ("candidates", candidates);
  return j;
}

/** The image corners' distance to PLUS's matrix, mm (-1 when the file has no PLUS result). */
double
cornersToPlus (const NWireCalibrationResult &r, const NWireData &data)
{
  if (data.plus_calibration_mean_mm < 0)
    return -1;
  return imageCornerDistance (r.image_to_probe, data.plus_image_to_probe, std::max (1, data.image_size.x ()) - 1,
                              std::max (1, data.image_size.y ()) - 1);
}

void
appendErrors (std::string &out, const char *name, const CalibrationErrors &e)
{
  appendf (out, "  %-11s %4zu points: %.4f   all %.4f +- %.4f, max %.3f   dots to wires %.4f\n", name, e.points,
           e.trimmed_mean_mm, e.mean_mm, e.stddev_mm, e.max_mm, e.wire_line_mean_mm);
}

void
appendWireErrors (std::string &out, const NWireCalibrationResult &r)
{
  appendf (out, "2D mean error per wire, px (segmented - wire crossing the image plane)%s:\n",
           r.validation.points ? "; shift = validation - calibration" : "");
  for (std::size_t i = 0; i < r.calibration.wire_names.size (); ++i)
  {
    appendf (out, "  %-10s calibration %8.3f %8.3f", r.calibration.wire_names[i].c_str (),
             r.calibration.wire_mean_px[i].x (), r.calibration.wire_mean_px[i].y ());
    if (r.validation.points)
    {
      const Eigen::Vector2d shift = r.validation.wire_mean_px[i] - r.calibration.wire_mean_px[i];
      appendf (out, "   validation %8.3f %8.3f   shift %7.3f %7.3f", r.validation.wire_mean_px[i].x (),
               r.validation.wire_mean_px[i].y (), shift.x (), shift.y ());
    }
    out += "\n";
  }
}
} // namespace

std::string
matrixText (const Eigen::Matrix4d &m)
{
  std::ostringstream s;
  s.precision (9);
  for (int r = 0; r < 4; ++r)
  {
    s << "   ";
    for (int c = 0; c < 4; ++c)
      s << " " << m (r, c);
    s << "\n";
  }
  return s.str ();
}

Json
matrixJson (const Eigen::Matrix4d &m)
{
  Json j;
  for (int i = 0; i < 16; ++i)
    j.set (std::to_string (i / 4) + std::to_string (i % 4), m (i / 4, i % 4));
  return j;
}

std::string
nwireReportText (const NWireCalibrationResult &r, const NWireData &data, const NWireCalibrationOptions &o)
{
  std::string out;
  appendSelection (out, r.selection);
  std::ostringstream trim;
  trim << o.trim_fraction;
  appendf (out, "N-wire calibration: %s%s%s\n", r.model.label ().c_str (),
           o.trim_fraction > 0 ? (", worst " + trim.str () + " re-solved without").c_str () : "",
           o.estimate_time_offset ? ", with the time offset" : "");
  out += "ImageToProbe:\n" + matrixText (r.image_to_probe);
  if (o.estimate_time_offset)
    appendf (out, "Temporal offset: %.4f s (a frame's pose is the tracker's at its timestamp + this)\n", r.time_offset_s);
  out += "3D reprojection error, mm (PLUS measure = mean over the best 95 %; then all points; then every dot's "
         "distance to its wire)\n";
  appendErrors (out, "calibration", r.calibration);
  if (std::isfinite (r.cross_validated_mm))
    appendf (out, "  cross-validated (held-out calibration frames): %.4f\n", r.cross_validated_mm);
  if (r.validation.points)
    appendErrors (out, "validation", r.validation);
  if (data.plus_calibration_mean_mm >= 0)
    appendf (out, "PLUS's result in the file: calibration %.4f, validation %.4f mm; image corners within %.3f mm of its "
                  "matrix\n", data.plus_calibration_mean_mm, data.plus_validation_mean_mm, cornersToPlus (r, data));
  if (!r.parameter_stddev.empty ())
  {
    const auto &sd = r.parameter_stddev;
    appendf (out, "Standard deviations: rotation %.4f %.4f %.4f deg, translation %.4f %.4f %.4f mm, scales %.2e %.2e mm/px",
             sd[0] * 180 / M_PI, sd[1] * 180 / M_PI, sd[2] * 180 / M_PI, sd[3], sd[4], sd[5], sd[6], sd[7]);
    if (r.model.shear)
      appendf (out, ", shear %.2e mm/px", sd[8]);
    if (o.estimate_time_offset)
      appendf (out, ", time offset %.2e s", sd.back ());
    out += "\n";
  }
  appendWireErrors (out, r);
  appendf (out, "Outliers (3D error > %g mm): %zu of %zu calibration points\n", o.outlier_mm, r.outliers.size (),
           r.calibration.points);
  return out;
}

Json
nwireReportJson (const NWireCalibrationResult &r, const NWireData &data, const NWireCalibrationOptions &o)
{
  Json j, sd, warnings;
  std::vector<std::string> names{"rx_rad", "ry_rad", "rz_rad", "tx_mm", "ty_mm", "tz_mm", "sx_mm_per_px", "sy_mm_per_px"};
  if (r.model.shear)
    names.push_back ("shear_mm_per_px");
  if (o.estimate_time_offset)
    names.push_back ("time_offset_s");
  for (std::size_t i = 0; i < r.parameter_stddev.size () && i < names.size (); ++i)
    sd.set (names[i], r.parameter_stddev[i]);
  for (std::size_t i = 0; i < r.warnings.size (); ++i)
    warnings.set (std::to_string (i + 1), r.warnings[i]);
  if (o.estimate_time_offset)
    j.set ("time_offset_s", r.time_offset_s);
  j.set ("mode", "nwire")
      .set ("image_to_probe", matrixJson (r.image_to_probe))
      .set ("calibration", errorsJson (r.calibration))
      .set ("validation", errorsJson (r.validation))
      .set ("parameter_stddev", sd)
      .set ("poorly_conditioned", r.poorly_conditioned)
      .set ("conditioning_note", r.conditioning_note)
      .set ("outliers", r.outliers.size ())
      .set ("estimate_shear", r.model.shear)
      .set ("robust_scale_mm", r.model.robust_scale_mm)
      .set ("residual", r.model.residual == NWireResidual::wire_lines ? "lines" : "middle")
      .set ("selection", selectionJson (r.selection))
      .set ("cross_validated_mm", r.cross_validated_mm)
      .set ("warnings", warnings)
      .set ("trim_fraction", o.trim_fraction)
      .set ("ceres", r.ceres_summary);
  if (data.plus_calibration_mean_mm >= 0)
    j.set ("plus_calibration_mean_mm", data.plus_calibration_mean_mm)
        .set ("plus_validation_mean_mm", data.plus_validation_mean_mm)
        .set ("corner_distance_to_plus_mm", cornersToPlus (r, data));
  return j;
}

std::string
targetReportText (const std::string &mode, const TargetCalibrationResult &r, const TargetCalibrationOptions &o)
{
  const bool point = mode == "point";
  std::string out;
  appendf (out, "%s calibration: minimised the 3D %s over rotation, translation, 2 scales and the %s (Huber %g mm)\n",
           mode.c_str (), point ? "distance to the target" : "distance to the wall", point ? "target position" : "plane",
           o.robust_scale_mm);
  out += "ImageToProbe:\n" + matrixText (r.image_to_probe);
  if (point)
    appendf (out, "Target (Reference frame): %.4f %.4f %.4f mm\n", r.target.x (), r.target.y (), r.target.z ());
  else
    appendf (out, "Wall (Reference frame): normal %.5f %.5f %.5f, offset %.4f mm\n", r.target.x (), r.target.y (),
             r.target.z (), r.plane_offset);
  appendf (out, "Residual over %zu points: mean %.4f, rms %.4f, max %.4f mm\n", r.points, r.mean_mm, r.rms_mm, r.max_mm);
  return out;
}

Json
targetReportJson (const std::string &mode, const TargetCalibrationResult &r)
{
  Json j, sd;
  for (std::size_t i = 0; i < r.parameter_stddev.size (); ++i)
    sd.set (std::to_string (i), r.parameter_stddev[i]);
  j.set ("mode", mode)
      .set ("image_to_probe", matrixJson (r.image_to_probe))
      .set ("points", r.points)
      .set ("mean_mm", r.mean_mm)
      .set ("rms_mm", r.rms_mm)
      .set ("max_mm", r.max_mm)
      .set ("parameter_stddev", sd)
      .set ("poorly_conditioned", r.poorly_conditioned)
      .set ("conditioning_note", r.conditioning_note)
      .set ("ceres", r.ceres_summary);
  return j;
}

std::string
selfReportText (const SelfCalibrationResult &r, const SelfCalibrationOptions &o, const std::string &calibration_source)
{
  std::string out;
  appendf (out, "Self-consistency: %zu frames, %zu mask pixels, %zu boundary points (%zu fitted), voxel %g mm\n",
           r.frames, r.mask_points, r.boundary_points, std::min (r.boundary_points, o.max_points), o.voxel_mm);
  out += "  round  points  J before  J after  step  corners moved  rotation\n";
  for (std::size_t i = 0; i < r.rounds.size (); ++i)
  {
    const auto &rd = r.rounds[i];
    appendf (out, "  %5zu  %6zu  %8.4f  %7.4f  %4.2f  %10.4f mm  %6.4f deg\n", i + 1, rd.points, rd.residual_mm,
             rd.residual_after_mm, rd.step, rd.corner_change_mm, rd.rotation_change_deg);
  }
  out += "Initial ImageToProbe (" + calibration_source + "):\n" + matrixText (r.initial);
  out += "Refined ImageToProbe:\n" + matrixText (r.image_to_probe);
  appendf (out, "Change: image centre %.4f mm, image corners up to %.4f mm, rotation %.4f deg\n", r.centre_change_mm,
           r.corner_change_mm, r.rotation_change_deg);
  appendf (out, "Consistency J (mean boundary-point distance to the sweep's own surface, capped at %g mm): %.4f -> %.4f "
                "mm\n", o.max_distance_mm, r.residual_before_mm, r.residual_after_mm);
  if (o.estimate_time_offset)
    appendf (out, "Temporal offset: %.4f s (a frame's pose is the tracker's at its timestamp + this)\n", r.time_offset_s);
  appendf (out, "Orientation spread: %.2f deg\n", r.orientation_spread_deg);
  return out;
}

Json
selfReportJson (const SelfCalibrationResult &r, const SelfCalibrationOptions &o, const std::string &sequence)
{
  Json j, rounds;
  for (std::size_t i = 0; i < r.rounds.size (); ++i)
  {
    const auto &rd = r.rounds[i];
    Json jr;
    jr.set ("points", rd.points).set ("j_before_mm", rd.residual_mm).set ("j_after_mm", rd.residual_after_mm);
    jr.set ("step", rd.step).set ("corner_change_mm", rd.corner_change_mm);
    jr.set ("rotation_change_deg", rd.rotation_change_deg);
    rounds.set (std::to_string (i + 1), jr);
  }
  j.set ("mode", "self").set ("sequence", sequence).set ("initial", matrixJson (r.initial));
  j.set ("image_to_probe", matrixJson (r.image_to_probe)).set ("centre_change_mm", r.centre_change_mm);
  j.set ("corner_change_mm", r.corner_change_mm).set ("rotation_change_deg", r.rotation_change_deg);
  j.set ("j_before_mm", r.residual_before_mm).set ("j_after_mm", r.residual_after_mm).set ("converged", r.converged);
  j.set ("frames", r.frames).set ("boundary_points", r.boundary_points).set ("orientation_spread_deg", r.orientation_spread_deg);
  j.set ("poorly_conditioned", r.poorly_conditioned).set ("conditioning_note", r.conditioning_note);
  if (o.estimate_time_offset)
    j.set ("time_offset_s", r.time_offset_s);
  j.set ("rounds", rounds);
  return j;
}
} // namespace pcl_neural_sdf
