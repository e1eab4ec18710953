// pcl_us_calibrate: refine the ultrasound image-to-probe calibration with Ceres (N-wire phantom, PLUS fCal data; point
// target; single wall; self-consistency of a tracked mask sweep).
#include "freehand_input.h"
#include "neural_options.h"

#include <pcl_neural_sdf/calibration/self_calibration.h>

#include <pcl_neural_sdf/calibration/nwire_calibration.h>
#include <pcl_neural_sdf/calibration/target_calibration.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>
#include <pcl_neural_sdf/io/plus_config.h>

#include <cmath>
#include <cstdio>
#include <sstream>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::tools;

namespace
{
std::vector<OptionDoc>
optionDocs ()
{
  const NWireCalibrationOptions d;
  const SelfCalibrationOptions sc;
  std::string candidates;
  for (double c : d.robust_candidates_mm)
    candidates += (candidates.empty () ? "" : ", ") + num (c);
  std::vector<OptionDoc> docs{
          choiceOption ("-mode", "nwire", "nwire (N-wire phantom, PLUS fCal results) | point (cross-wire / stylus tip) | plane "
                                          "(single wall) | self (a tracked mask sweep agrees with one surface)",
                        {"nwire", "point", "plane", "self"}),
          {"-points", true, "", "point, plane: CSV frame,u,v,ProbeToTracker(16),ReferenceToTracker(16), one line per segmented point"},
          {"-init", true, "", "plane: PLUS config with the starting <Transform From=\"Image\" To=\"Probe\">"},
          {"-results", true, "", "nwire: fCal results XML (segmented wire dots + tracked frames)"},
          {"-config", true, "", "nwire: PLUS device-set config with the phantom definition and Phantom->Reference; "
                                "self: PLUS config with the initial Image->Probe (else the sequence's ImageToProbe)"},
          {"-o", true, "", "write a PLUS config holding <Transform From=\"Image\" To=\"Probe\" Matrix=... Error=...>"},
          {"-robust", true, "auto", "Huber loss scale on the residual, mm (0 = least squares); nwire: auto = chosen by "
                                    "cross-validation among " + candidates + "; point, plane: auto = " +
                                    num (TargetCalibrationOptions{}.robust_scale_mm) + "; self: auto = " + num (sc.robust_scale_mm)},
          choiceOption ("-shear", "auto", "nwire: auto (cross-validated) | on (9 parameters: rotation, translation, 2 scales, "
                                          "shear, as PLUS) | off (8)", {"auto", "on", "off"}),
          {"-no_shear", false, "off", "nwire: the same as -shear off"},
          choiceOption ("-residual", "auto", "nwire: auto (cross-validated) | middle (PLUS's 3D middle-wire point) | lines (every "
                                             "dot's distance to its wire line)", {"auto", "middle", "lines"}),
          integerOption ("-folds", d.folds, "nwire: k of the k-fold cross-validation over calibration frames, contiguous in "
                                            "time (0 = none, with -robust, -shear and -residual all given)", 0, 1000),
          numberOption ("-trim", d.trim_fraction, "nwire: re-solve without this worst fraction of (frame, N) observations (0 = off)", 0, 0.49),
          numberOption ("-outlier", d.outlier_mm, "nwire: report calibration points with a 3D error above this, mm", 0, 1e6),
          integerOption ("-min_frames", double (d.min_frames), "nwire: fewer calibration frames is an error (point, plane: 6)", 1, 1e6),
          numberOption ("-voxel", sc.voxel_mm, "self: voxel size of the intermediate surfaces, mm", 0.01, 100),
          integerOption ("-rounds", sc.rounds, "self: reconstruct -> fit rounds at most", 1, 1000),
          integerOption ("-max_points", double (sc.max_points), "self: mask-boundary points in the fit (a seeded random subset)", 10, 1e8),
          numberOption ("-max_distance", sc.max_distance_mm, "self: boundary points farther from the surface are left out, mm", 0.001, 1000),
          {"-estimate_scale", false, "off", "self: refine the pixel scales too"},
          {"-estimate_time_offset", false, "off", "nwire, self: refine the temporal offset (tracker latency) too: poses at "
                                                  "timestamp + dt, moved along their velocities"},
          integerOption ("-seed", double (sc.seed), "self: seed of the point subset", 0, 9e15),
          {"-mesh", true, "", "self: write the surface of the refined calibration (.ply/.stl/.obj/.vtk)"},
          {"-json", true, "", "write the result as JSON"},
          {"-h", false, "", "this help"}};
  for (OptionDoc m : maskSequenceOptionDocs ())  // self: the sequence's frame, interval and pixel selection
    if (m.name != "-config")
    {
      m.help = "self: " + m.help;
      docs.push_back (m);
    }
  return docs;
}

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

/** Keys "00" … "33": row, column. */
Json
matrixJson (const Eigen::Matrix4d &m)
{
  Json j;
  for (int i = 0; i < 16; ++i)
    j.set (std::to_string (i / 4) + std::to_string (i % 4), m (i / 4, i % 4));
  return j;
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

/** The cross-validation table: each candidate setting's held-out error, the chosen one marked, and why. */
void
printSelection (const NWireModelSelection &sel)
{
  if (sel.folds == 0)
  {
    std::printf ("Setting: %s\n", sel.reason.c_str ());
    return;
  }
  std::printf ("Cross-validation, %d folds of consecutive frames (held-out error: PLUS measure, mean of all), mm:\n", sel.folds);
  for (std::size_t i = 0; i < sel.candidates.size (); ++i)
  {
    const auto &c = sel.candidates[i];
    if (!c.failure.empty ())
      std::printf ("    %-44s failed: %s\n", c.model.label ().c_str (), c.failure.c_str ());
    else
      std::printf ("  %s %-44s %.4f   %.4f mm\n", i == sel.chosen ? "*" : " ", c.model.label ().c_str (), c.cv_mm, c.cv_mean_mm);
  }
  std::printf ("Choice: %s\n", sel.reason.c_str ());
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

/** Point-target and plane modes: 11 unknowns each (ImageToProbe 8 + the target 3). */
int
runTarget (const std::string &mode, const std::string &points_csv, const std::string &init_config, const std::string &out,
           const std::string &json_path, double robust_scale_mm)
{
  TargetCalibrationOptions o;
  if (robust_scale_mm >= 0)
    o.robust_scale_mm = robust_scale_mm;
  PhaseTimer timer;
  timer.start ("loading_s", "Reading " + points_csv);
  std::vector<TrackedImagePoints> frames;
  ImageToProbeParameters init;
  try
  {
    frames = readTrackedImagePointsCsv (points_csv);
    if (mode == "plane")
      init = ImageToProbeParameters::fromMatrix (readConfigTransform (init_config, "Image", "Probe"));
  }
  catch (const std::exception &e)
  {
    throw ToolError (e.what ());
  }
  timer.stop (std::to_string (frames.size ()) + " frames");
  timer.start ("calibration_s", mode == "point" ? "Point-target calibration (linear start, then Ceres)"
                                                : "Plane calibration (Ceres from the -init matrix)");
  TargetCalibrationResult r;
  try
  {
    r = mode == "point" ? calibratePointTarget (frames, o) : calibratePlane (frames, init, o);
  }
  catch (const std::exception &e)
  {
    throw ToolError (points_csv + ": " + e.what ());
  }
  timer.stop ();
  std::printf ("%s calibration: minimised the 3D %s over rotation, translation, 2 scales and the %s (Huber %g mm)\n",
               mode.c_str (), mode == "point" ? "distance to the target" : "distance to the wall",
               mode == "point" ? "target position" : "plane", o.robust_scale_mm);
  std::printf ("ImageToProbe:\n%s", matrixText (r.image_to_probe).c_str ());
  if (mode == "point")
    std::printf ("Target (Reference frame): %.4f %.4f %.4f mm\n", r.target.x (), r.target.y (), r.target.z ());
  else
    std::printf ("Wall (Reference frame): normal %.5f %.5f %.5f, offset %.4f mm\n", r.target.x (), r.target.y (), r.target.z (),
                 r.plane_offset);
  std::printf ("Residual over %zu points: mean %.4f, rms %.4f, max %.4f mm\n", r.points, r.mean_mm, r.rms_mm, r.max_mm);
  if (r.poorly_conditioned)
    std::fprintf (stderr, "pcl_us_calibrate: warning: poorly conditioned: %s\n", r.conditioning_note.c_str ());
  if (!out.empty ())
    writeConfig (out, {{{"Image", "Probe"}, r.image_to_probe}}, {r.rms_mm});
  if (!json_path.empty ())
  {
    Json j, sd;
    const Json m = matrixJson (r.image_to_probe);
    for (std::size_t i = 0; i < r.parameter_stddev.size (); ++i)
      sd.set (std::to_string (i), r.parameter_stddev[i]);
    j.set ("mode", mode)
        .set ("image_to_probe", m)
        .set ("points", r.points)
        .set ("mean_mm", r.mean_mm)
        .set ("rms_mm", r.rms_mm)
        .set ("max_mm", r.max_mm)
        .set ("parameter_stddev", sd)
        .set ("poorly_conditioned", r.poorly_conditioned)
        .set ("conditioning_note", r.conditioning_note)
        .set ("ceres", r.ceres_summary);
    saveJson (json_path, j);
  }
  return 0;
}

/** Self-consistency mode: refine ImageToProbe so the mask boundaries of the sweep agree with one surface. */
int
runSelf (int argc, char **argv, const std::string &sequence, const std::string &out, const std::string &json_path,
         double robust_scale_mm)
{
  SelfCalibrationOptions o;
  std::string mesh_path;
  if (robust_scale_mm >= 0)
    o.robust_scale_mm = robust_scale_mm;
  parseValue (argc, argv, "-voxel", o.voxel_mm);
  parseValue (argc, argv, "-rounds", o.rounds);
  parseValue (argc, argv, "-max_points", o.max_points);
  parseValue (argc, argv, "-max_distance", o.max_distance_mm);
  parseValue (argc, argv, "-seed", o.seed);
  parseValue (argc, argv, "-mesh", mesh_path);
  o.estimate_scale = hasSwitch (argc, argv, "-estimate_scale");
  o.estimate_time_offset = hasSwitch (argc, argv, "-estimate_time_offset");
  if (!mesh_path.empty ())
    checkWritable (mesh_path, {".ply", ".stl", ".obj", ".vtk"});
  PhaseTimer timer;
  const MaskSequence ms = loadMaskSequence (argc, argv, sequence, timer);
  timer.start ("calibration_s", "Self-consistency refinement (majority surface <-> Ceres point-to-plane fit)");
  SelfCalibrationResult r;
  try
  {
    r = refineCalibrationBySelfConsistency (ms.sequence, ms.mapper, o);
  }
  catch (const std::exception &e)
  {
    throw ToolError (sequence + ": " + e.what ());
  }
  timer.stop (std::to_string (r.rounds.size ()) + " rounds" + (r.converged ? "" : " (round limit)"));
  std::printf ("Self-consistency: %zu frames, %zu mask pixels, %zu boundary points (%zu fitted), voxel %g mm\n", r.frames,
               r.mask_points, r.boundary_points, std::min (r.boundary_points, o.max_points), o.voxel_mm);
  std::printf ("  round  points  J before  J after  step  corners moved  rotation\n");
  for (std::size_t i = 0; i < r.rounds.size (); ++i)
  {
    const auto &rd = r.rounds[i];
    std::printf ("  %5zu  %6zu  %8.4f  %7.4f  %4.2f  %10.4f mm  %6.4f deg\n", i + 1, rd.points, rd.residual_mm,
                 rd.residual_after_mm, rd.step, rd.corner_change_mm, rd.rotation_change_deg);
  }
  std::printf ("Initial ImageToProbe (%s):\n%s", ms.calibration_source.c_str (), matrixText (r.initial).c_str ());
  std::printf ("Refined ImageToProbe:\n%s", matrixText (r.image_to_probe).c_str ());
  std::printf ("Change: image centre %.4f mm, image corners up to %.4f mm, rotation %.4f deg\n", r.centre_change_mm,
               r.corner_change_mm, r.rotation_change_deg);
  std::printf ("Consistency J (mean boundary-point distance to the sweep's own surface, capped at %g mm): %.4f -> %.4f mm\n",
               o.max_distance_mm, r.residual_before_mm, r.residual_after_mm);
  if (o.estimate_time_offset)
    std::printf ("Temporal offset: %.4f s (a frame's pose is the tracker's at its timestamp + this)\n", r.time_offset_s);
  std::printf ("Orientation spread: %.2f deg\n", r.orientation_spread_deg);
  if (r.poorly_conditioned)
    std::fprintf (stderr, "pcl_us_calibrate: warning: poorly conditioned: %s\n", r.conditioning_note.c_str ());
  if (!out.empty ())
    writeConfig (out, {{{"Image", "Probe"}, r.image_to_probe}}, {r.residual_after_mm});
  if (!mesh_path.empty ())
    saveMesh (mesh_path, r.surface);
  if (!json_path.empty ())
  {
    Json j, rounds, timings;
    for (std::size_t i = 0; i < r.rounds.size (); ++i)
    {
      Json rd;
      rd.set ("points", r.rounds[i].points).set ("j_before_mm", r.rounds[i].residual_mm).set ("j_after_mm", r.rounds[i].residual_after_mm);
      rd.set ("step", r.rounds[i].step).set ("corner_change_mm", r.rounds[i].corner_change_mm);
      rd.set ("rotation_change_deg", r.rounds[i].rotation_change_deg);
      rounds.set (std::to_string (i + 1), rd);
    }
    for (const auto &kv : timer.phases ())
      timings.set (kv.first, kv.second);
    j.set ("mode", "self").set ("sequence", sequence).set ("initial", matrixJson (r.initial));
    j.set ("image_to_probe", matrixJson (r.image_to_probe)).set ("centre_change_mm", r.centre_change_mm);
    j.set ("corner_change_mm", r.corner_change_mm).set ("rotation_change_deg", r.rotation_change_deg);
    j.set ("j_before_mm", r.residual_before_mm).set ("j_after_mm", r.residual_after_mm).set ("converged", r.converged);
    j.set ("frames", r.frames).set ("boundary_points", r.boundary_points).set ("orientation_spread_deg", r.orientation_spread_deg);
    j.set ("poorly_conditioned", r.poorly_conditioned).set ("conditioning_note", r.conditioning_note);
    if (o.estimate_time_offset)
      j.set ("time_offset_s", r.time_offset_s);
    j.set ("rounds", rounds).set ("timings", timings);
    saveJson (json_path, j);
  }
  return 0;
}

int
run (int argc, char **argv)
{
  const auto docs = optionDocs ();
  rejectUnknown (argc, argv, docs);
  const auto positional = positionalArguments (argc, argv, docs);
  std::string mode = "nwire", results, config, out, json_path;
  NWireCalibrationOptions o;
  parseValue (argc, argv, "-mode", mode);
  parseValue (argc, argv, "-results", results);
  parseValue (argc, argv, "-config", config);
  parseValue (argc, argv, "-o", out);
  parseValue (argc, argv, "-json", json_path);
  std::string robust = "auto", shear = "auto", residual = "auto";
  parseValue (argc, argv, "-robust", robust);
  parseValue (argc, argv, "-shear", shear);
  parseValue (argc, argv, "-residual", residual);
  parseValue (argc, argv, "-folds", o.folds);
  parseValue (argc, argv, "-trim", o.trim_fraction);
  parseValue (argc, argv, "-outlier", o.outlier_mm);
  parseValue (argc, argv, "-min_frames", o.min_frames);
  o.estimate_time_offset = hasSwitch (argc, argv, "-estimate_time_offset");
  if (robust != "auto")
  {
    std::istringstream rs (robust);
    if (!(rs >> o.robust_scale_mm) || !rs.eof () || !(o.robust_scale_mm >= 0) || !std::isfinite (o.robust_scale_mm))
      throw ToolError ("option -robust: auto or a Huber scale >= 0 in mm (0 = least squares), not '" + robust + "'");
  }
  if (hasSwitch (argc, argv, "-no_shear"))
    shear = "off";
  if (shear != "auto" && shear != "on" && shear != "off")
    throw ToolError ("option -shear: use auto, on or off, not '" + shear + "'");
  o.shear = shear == "on" ? NWireShear::with : shear == "off" ? NWireShear::without : NWireShear::automatic;
  if (residual != "auto" && residual != "middle" && residual != "lines")
    throw ToolError ("option -residual: use auto, middle or lines, not '" + residual + "'");
  o.residual = residual == "middle" ? NWireResidual::middle_wire
                                    : residual == "lines" ? NWireResidual::wire_lines : NWireResidual::automatic;
  if (o.folds < 0 || o.folds == 1)
    throw ToolError ("option -folds: 0 (no cross-validation) or at least 2, not " + std::to_string (o.folds));
  std::string points_csv, init_config;
  parseValue (argc, argv, "-points", points_csv);
  parseValue (argc, argv, "-init", init_config);
  if (mode != "nwire" && mode != "point" && mode != "plane" && mode != "self")
    throw ToolError ("option -mode: use nwire, point, plane or self, not '" + mode + "'");
  if (mode == "self" ? positional.size () != 1 : !positional.empty ())
    throw ToolError (mode == "self" ? "-mode self needs one tracked sequence (SEQUENCE.igs.mha)"
                                    : "unexpected argument '" + positional[0] + "' (see -h)");
  if (mode == "nwire" && (results.empty () || config.empty ()))
    throw ToolError ("-mode nwire needs -results FCAL_RESULTS.xml and -config DEVICE_SET.xml");
  if ((mode == "point" || mode == "plane") && points_csv.empty ())
    throw ToolError ("-mode " + mode + " needs -points FRAMES.csv");
  if (mode == "plane" && init_config.empty ())
    throw ToolError ("-mode plane needs -init CONFIG.xml with a starting Image->Probe transform (no linear start exists)");
  if (!out.empty ())
    checkWritable (out, {".xml"});
  if (!json_path.empty ())
    checkWritable (json_path, {".json"});
  if (mode == "self")
    return runSelf (argc, argv, positional[0], out, json_path, o.robust_scale_mm);
  if (mode != "nwire")
    return runTarget (mode, points_csv, init_config, out, json_path, o.robust_scale_mm);

  PhaseTimer timer;
  timer.start ("loading_s", "Reading " + results + " and " + config);
  NWireData data;
  try
  {
    data = readFcalNWireData (results, config);
  }
  catch (const std::exception &e)
  {
    throw ToolError (e.what ());
  }
  timer.stop (std::to_string (data.calibration.size ()) + " calibration, " + std::to_string (data.validation.size ()) +
              " validation frames, " + std::to_string (data.patterns.size ()) + " N patterns");
  timer.start ("calibration_s", "N-wire calibration (cross-validated choice of the setting, linear start, then Ceres)");
  NWireCalibrationResult r;
  try
  {
    r = calibrateNWire (data, o);
  }
  catch (const std::exception &e)
  {
    throw ToolError (results + ": " + e.what ());
  }
  timer.stop (std::to_string (r.ceres_iterations) + " Ceres iterations");

  const bool have_plus = data.plus_calibration_mean_mm >= 0;
  printSelection (r.selection);
  std::printf ("N-wire calibration: %s%s%s\n", r.model.label ().c_str (),
               o.trim_fraction > 0 ? (", worst " + num (o.trim_fraction) + " re-solved without").c_str () : "",
               o.estimate_time_offset ? ", with the time offset" : "");
  std::printf ("ImageToProbe:\n%s", matrixText (r.image_to_probe).c_str ());
  if (o.estimate_time_offset)
    std::printf ("Temporal offset: %.4f s (a frame's pose is the tracker's at its timestamp + this)\n", r.time_offset_s);
  std::printf ("3D reprojection error, mm (PLUS measure = mean over the best 95 %%; then all points; then every dot's "
               "distance to its wire)\n");
  std::printf ("  calibration %4zu points: %.4f   all %.4f +- %.4f, max %.3f   dots to wires %.4f\n", r.calibration.points,
               r.calibration.trimmed_mean_mm, r.calibration.mean_mm, r.calibration.stddev_mm, r.calibration.max_mm,
               r.calibration.wire_line_mean_mm);
  if (std::isfinite (r.cross_validated_mm))
    std::printf ("  cross-validated (held-out calibration frames): %.4f\n", r.cross_validated_mm);
  if (r.validation.points)
    std::printf ("  validation  %4zu points: %.4f   all %.4f +- %.4f, max %.3f   dots to wires %.4f\n", r.validation.points,
                 r.validation.trimmed_mean_mm, r.validation.mean_mm, r.validation.stddev_mm, r.validation.max_mm,
                 r.validation.wire_line_mean_mm);
  double corners = -1;
  if (have_plus)
  {
    corners = imageCornerDistance (r.image_to_probe, data.plus_image_to_probe, std::max (1, data.image_size.x ()) - 1,
                                   std::max (1, data.image_size.y ()) - 1);
    std::printf ("PLUS's result in the file: calibration %.4f, validation %.4f mm; image corners within %.3f mm of its matrix\n",
                 data.plus_calibration_mean_mm, data.plus_validation_mean_mm, corners);
  }
  if (!r.parameter_stddev.empty ())
  {
    const auto &sd = r.parameter_stddev;
    std::printf ("Standard deviations: rotation %.4f %.4f %.4f deg, translation %.4f %.4f %.4f mm, scales %.2e %.2e mm/px",
                 sd[0] * 180 / M_PI, sd[1] * 180 / M_PI, sd[2] * 180 / M_PI, sd[3], sd[4], sd[5], sd[6], sd[7]);
    if (r.model.shear)
      std::printf (", shear %.2e mm/px", sd[8]);
    if (o.estimate_time_offset)
      std::printf (", time offset %.2e s", sd.back ());
    std::printf ("\n");
  }
  std::printf ("2D mean error per wire, px (segmented - wire crossing the image plane)%s:\n",
               r.validation.points ? "; shift = validation - calibration" : "");
  for (std::size_t i = 0; i < r.calibration.wire_names.size (); ++i)
  {
    std::printf ("  %-10s calibration %8.3f %8.3f", r.calibration.wire_names[i].c_str (), r.calibration.wire_mean_px[i].x (),
                 r.calibration.wire_mean_px[i].y ());
    if (r.validation.points)
    {
      const Eigen::Vector2d shift = r.validation.wire_mean_px[i] - r.calibration.wire_mean_px[i];
      std::printf ("   validation %8.3f %8.3f   shift %7.3f %7.3f", r.validation.wire_mean_px[i].x (),
                   r.validation.wire_mean_px[i].y (), shift.x (), shift.y ());
    }
    std::printf ("\n");
  }
  std::printf ("Outliers (3D error > %g mm): %zu of %zu calibration points\n", o.outlier_mm, r.outliers.size (), r.calibration.points);
  if (r.poorly_conditioned)
    std::fprintf (stderr, "pcl_us_calibrate: warning: poorly conditioned: %s\n", r.conditioning_note.c_str ());
  for (const auto &w : r.warnings)
    std::fprintf (stderr, "pcl_us_calibrate: warning: %s\n", w.c_str ());

  if (!out.empty ())
  {
    timer.start ("saving_s", "Writing " + out);
    writeConfig (out, {{{"Image", "Probe"}, r.image_to_probe}},
                 {r.validation.points ? r.validation.trimmed_mean_mm : r.calibration.trimmed_mean_mm});
    timer.stop ();
  }
  if (!json_path.empty ())
  {
    Json j;
    const Json m = matrixJson (r.image_to_probe);
    Json sd;
    std::vector<std::string> names{"rx_rad", "ry_rad", "rz_rad", "tx_mm", "ty_mm", "tz_mm", "sx_mm_per_px", "sy_mm_per_px"};
    if (r.model.shear)
      names.push_back ("shear_mm_per_px");
    if (o.estimate_time_offset)
      names.push_back ("time_offset_s");
    for (std::size_t i = 0; i < r.parameter_stddev.size () && i < names.size (); ++i)
      sd.set (names[i], r.parameter_stddev[i]);
    Json timings, warnings;
    for (const auto &kv : timer.phases ())
      timings.set (kv.first, kv.second);
    for (std::size_t i = 0; i < r.warnings.size (); ++i)
      warnings.set (std::to_string (i + 1), r.warnings[i]);
    if (o.estimate_time_offset)
      j.set ("time_offset_s", r.time_offset_s);
    j.set ("mode", mode)
        .set ("image_to_probe", m)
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
        .set ("ceres", r.ceres_summary)
        .set ("timings", timings);
    if (have_plus)
      j.set ("plus_calibration_mean_mm", data.plus_calibration_mean_mm)
          .set ("plus_validation_mean_mm", data.plus_validation_mean_mm)
          .set ("corner_distance_to_plus_mm", corners);
    saveJson (json_path, j);
  }
  return 0;
}
} // namespace

int
main (int argc, char **argv)
{
  const ToolHelp help{"Ultrasound image-to-probe calibration with Ceres.\n"
                      "  -mode nwire: N-wire phantom (PLUS fCal results + device-set config): middle-wire points by\n"
                      "  similar triangles, a linear start, then Ceres; the loss, the parameters and the residual chosen by\n"
                      "  cross-validation over consecutive calibration frames; PLUS-style report, covariance, warnings when\n"
                      "  the validation frames disagree.\n"
                      "  -mode point: a fixed point target (cross-wire, stylus tip), one dot per frame; 11 unknowns.\n"
                      "  -mode plane: a single wall, its line segmented per frame; 11 unknowns, from -init.\n"
                      "  -mode self: a tracked mask sequence (sweeps from several directions): alternates the frames'\n"
                      "  majority-vote surface with a Ceres fit of ImageToProbe that puts the mask boundaries on it.",
                      {"-mode nwire -results fCal.results.xml -config PlusDeviceSet.xml [-o ImageToProbe.xml] [options]",
                       "-mode point -points frames.csv [-o ImageToProbe.xml]",
                       "-mode plane -points frames.csv -init start_config.xml [-o ImageToProbe.xml]",
                       "-mode self SEQUENCE.igs.mha [-config initial.xml] [-o ImageToProbe.xml] [-mesh surface.ply]"},
                      "",
                      optionDocs (),
                      "Ultrasound.Calibration",
                      "Image-to-probe calibration (pcl_us_calibrate)",
                      {{"sequence", "Tracked sequence (-mode self)", "-mode self: the tracked mask sequence (sweeps from several "
                        "directions); leave empty for nwire, point and plane", "file", false, ".mha,.nrrd"}}};
  return toolMain (argc, argv, "pcl_us_calibrate", help, run);
}
