// pcl_us_calibrate: refine the ultrasound image-to-probe calibration with Ceres (N-wire phantom, PLUS fCal data; point
// target; single wall; self-consistency of a tracked mask sweep).
#include "cli/freehand_input.h"
#include "cli/neural_options.h"

#include "cli/option_table.h"

#include <pcl_neural_sdf/calibration/calibration_report.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>
#include <pcl_neural_sdf/io/plus_config.h>

#include <cmath>
#include <cstdio>
#include <sstream>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::cli;

namespace
{
/** Every option of the tool, parsed once: the calibrations' own settings are the library's structs. */
struct CalibrateOptions
{
  std::string mode = "nwire", points, init, results, config, out, json, mesh;
  std::string robust = "auto", shear = "auto", residual = "auto";
  bool no_shear = false, estimate_time_offset = false;
  NWireCalibrationOptions nwire;
  SelfCalibrationOptions self;
};

const OptionTable<CalibrateOptions> &
optionTable ()
{
  using O = CalibrateOptions;
  static const OptionTable<O> t = [] {
    OptionTable<NWireCalibrationOptions> nwire;
    using N = NWireCalibrationOptions;
    nwire.number ("-folds", &N::folds, "nwire: k of the k-fold cross-validation over calibration frames, contiguous in "
                                       "time (0 = none, with -robust, -shear and -residual all given)", 0, 1000, "")
        .number ("-trim", &N::trim_fraction, "nwire: re-solve without this worst fraction of (frame, N) observations (0 = off)", 0, 0.49, "")
        .number ("-outlier", &N::outlier_mm, "nwire: report calibration points with a 3D error above this, mm", 0, 1e6, "")
        .number ("-min_frames", &N::min_frames, "nwire: fewer calibration frames is an error (point, plane: 6)", 1, 1e6, "");
    OptionTable<SelfCalibrationOptions> self;
    using S = SelfCalibrationOptions;
    self.number ("-voxel", &S::voxel_mm, "self: voxel size of the intermediate surfaces, mm", 0.01, 100, "")
        .number ("-rounds", &S::rounds, "self: reconstruct -> fit rounds at most", 1, 1000, "")
        .number ("-max_points", &S::max_points, "self: mask-boundary points in the fit (a seeded random subset)", 10, 1e8, "")
        .number ("-max_distance", &S::max_distance_mm, "self: boundary points farther from the surface are left out, mm", 0.001, 1000, "")
        .flag ("-estimate_scale", &S::estimate_scale, true, "self: refine the pixel scales too")
        .number ("-seed", &S::seed, "self: seed of the point subset", 0, 9e15, "");
    std::string candidates;
    for (double c : N ().robust_candidates_mm)
      candidates += (candidates.empty () ? "" : ", ") + num (c);
    OptionTable<O> t;
    t.choice ("-mode", &O::mode, "nwire (N-wire phantom, PLUS fCal results) | point (cross-wire / stylus tip) | plane "
                                 "(single wall) | self (a tracked mask sweep agrees with one surface)",
              {{"nwire", "nwire"}, {"point", "point"}, {"plane", "plane"}, {"self", "self"}}, "")
        .text ("-points", &O::points, "point, plane: CSV frame,u,v,ProbeToTracker(16),ReferenceToTracker(16), one line per segmented point", "")
        .text ("-init", &O::init, "plane: PLUS config with the starting <Transform From=\"Image\" To=\"Probe\">", "")
        .text ("-results", &O::results, "nwire: fCal results XML (segmented wire dots + tracked frames)", "")
        .text ("-config", &O::config, "nwire: PLUS device-set config with the phantom definition and Phantom->Reference; "
                                      "self: PLUS config with the initial Image->Probe (else the sequence's ImageToProbe)", "")
        .text ("-o", &O::out, "write a PLUS config holding <Transform From=\"Image\" To=\"Probe\" Matrix=... Error=...>", "")
        .text ("-robust", &O::robust, "Huber loss scale on the residual, mm (0 = least squares); nwire: auto = chosen by "
                                      "cross-validation among " + candidates + "; point, plane: auto = " +
                                      num (TargetCalibrationOptions{}.robust_scale_mm) + "; self: auto = " +
                                      num (S ().robust_scale_mm), "")
        .choice ("-shear", &O::shear, "nwire: auto (cross-validated) | on (9 parameters: rotation, translation, 2 scales, "
                                      "shear, as PLUS) | off (8)", {{"auto", "auto"}, {"on", "on"}, {"off", "off"}}, "")
        .flag ("-no_shear", &O::no_shear, true, "nwire: the same as -shear off")
        .choice ("-residual", &O::residual, "nwire: auto (cross-validated) | middle (PLUS's 3D middle-wire point) | lines "
                                            "(every dot's distance to its wire line)",
                 {{"auto", "auto"}, {"middle", "middle"}, {"lines", "lines"}}, "")
        .nested (&O::nwire, nwire)
        .nested (&O::self, self)
        .flag ("-estimate_time_offset", &O::estimate_time_offset, true, "nwire, self: refine the temporal offset (tracker "
                                        "latency) too: poses at timestamp + dt, moved along their velocities")
        .text ("-mesh", &O::mesh, "self: write the surface of the refined calibration (.ply/.stl/.obj/.vtk)", "")
        .text ("-json", &O::json, "write the result as JSON", "");
    return t;
  }();
  return t;
}

std::vector<OptionDoc>
optionDocs ()
{
  std::vector<OptionDoc> docs = optionTable ().docs (CalibrateOptions ());
  docs.push_back ({"-h", false, "", "this help"});
  for (OptionDoc m : maskSequenceOptionDocs ())  // self: the sequence's frame, interval and pixel selection
    if (m.name != "-config")
    {
      m.help = "self: " + m.help;
      docs.push_back (m);
    }
  return docs;
}

/** The options as the calibrations take them, with the checks that concern several options. */
CalibrateOptions
parseOptions (const CommandLine &args)
{
  CalibrateOptions o;
  optionTable ().parse (args, o);
  if (o.robust != "auto")
  {
    std::istringstream rs (o.robust);
    double scale = -1;
    if (!(rs >> scale) || !rs.eof () || !(scale >= 0) || !std::isfinite (scale))
      throw ToolError ("option -robust: auto or a Huber scale >= 0 in mm (0 = least squares), not '" + o.robust + "'");
    o.nwire.robust_scale_mm = o.self.robust_scale_mm = scale;
  }
  if (o.no_shear)
    o.shear = "off";
  o.nwire.shear = o.shear == "on" ? NWireShear::with : o.shear == "off" ? NWireShear::without : NWireShear::automatic;
  o.nwire.residual = o.residual == "middle" ? NWireResidual::middle_wire
                     : o.residual == "lines" ? NWireResidual::wire_lines : NWireResidual::automatic;
  o.nwire.estimate_time_offset = o.self.estimate_time_offset = o.estimate_time_offset;
  if (o.nwire.folds == 1)
    throw ToolError ("option -folds: 0 (no cross-validation) or at least 2, not 1");
  const auto &positional = args.positional ();
  if (o.mode == "self" ? positional.size () != 1 : !positional.empty ())
    throw ToolError (o.mode == "self" ? "-mode self needs one tracked sequence (SEQUENCE.igs.mha)"
                                      : "unexpected argument '" + positional[0] + "' (see -h)");
  if (o.mode == "nwire" && (o.results.empty () || o.config.empty ()))
    throw ToolError ("-mode nwire needs -results FCAL_RESULTS.xml and -config DEVICE_SET.xml");
  if ((o.mode == "point" || o.mode == "plane") && o.points.empty ())
    throw ToolError ("-mode " + o.mode + " needs -points FRAMES.csv");
  if (o.mode == "plane" && o.init.empty ())
    throw ToolError ("-mode plane needs -init CONFIG.xml with a starting Image->Probe transform (no linear start exists)");
  if (!o.out.empty ())
    checkWritable (o.out, {".xml"});
  if (!o.json.empty ())
    checkWritable (o.json, {".json"});
  if (!o.mesh.empty ())
    checkWritable (o.mesh, meshExtensions ());
  return o;
}

void
warnIfPoorlyConditioned (bool poorly_conditioned, const std::string &note)
{
  if (poorly_conditioned)
    std::fprintf (stderr, "pcl_us_calibrate: warning: poorly conditioned: %s\n", note.c_str ());
}

/** "timings" from the phases, added to a report. */
void
saveReport (Json j, const PhaseTimer &timer, const std::string &path)
{
  if (path.empty ())
    return;
  Json timings;
  for (const auto &kv : timer.phases ())
    timings.set (kv.first, kv.second);
  j.set ("timings", timings);
  saveJson (path, j);
}

/** Point-target and plane modes: 11 unknowns each (ImageToProbe 8 + the target 3). */
int
runTarget (const CalibrateOptions &o)
{
  TargetCalibrationOptions to;
  if (o.robust != "auto")
    to.robust_scale_mm = o.nwire.robust_scale_mm;
  PhaseTimer timer;
  timer.start ("loading_s", "Reading " + o.points);
  std::vector<TrackedImagePoints> frames = readTrackedImagePointsCsv (o.points);
  ImageToProbeParameters init;
  if (o.mode == "plane")
    init = ImageToProbeParameters::fromMatrix (readConfigTransform (o.init, "Image", "Probe"));
  timer.stop (std::to_string (frames.size ()) + " frames");
  timer.start ("calibration_s", o.mode == "point" ? "Point-target calibration (linear start, then Ceres)"
                                                  : "Plane calibration (Ceres from the -init matrix)");
  TargetCalibrationResult r;
  try
  {
    r = o.mode == "point" ? calibratePointTarget (frames, to) : calibratePlane (frames, init, to);
  }
  catch (const std::exception &e)
  {
    throw ToolError (o.points + ": " + e.what ());
  }
  timer.stop ();
  std::fputs (targetReportText (o.mode, r, to).c_str (), stdout);
  warnIfPoorlyConditioned (r.poorly_conditioned, r.conditioning_note);
  if (!o.out.empty ())
    writeConfig (o.out, {{{"Image", "Probe"}, r.image_to_probe}}, {r.rms_mm});
  if (!o.json.empty ())
    saveJson (o.json, targetReportJson (o.mode, r));
  return 0;
}

/** Self-consistency mode: refine ImageToProbe so the mask boundaries of the sweep agree with one surface. */
int
runSelf (const CommandLine &args, const CalibrateOptions &o)
{
  const std::string &sequence = args.positional ()[0];
  PhaseTimer timer;
  const MaskSequence ms = loadMaskSequence (args, sequence, timer);
  timer.start ("calibration_s", "Self-consistency refinement (majority surface <-> Ceres point-to-plane fit)");
  SelfCalibrationResult r;
  try
  {
    r = refineCalibrationBySelfConsistency (ms.sequence, ms.mapper, o.self);
  }
  catch (const std::exception &e)
  {
    throw ToolError (sequence + ": " + e.what ());
  }
  timer.stop (std::to_string (r.rounds.size ()) + " rounds" + (r.converged ? "" : " (round limit)"));
  std::fputs (selfReportText (r, o.self, ms.calibration_source).c_str (), stdout);
  warnIfPoorlyConditioned (r.poorly_conditioned, r.conditioning_note);
  if (!o.out.empty ())
    writeConfig (o.out, {{{"Image", "Probe"}, r.image_to_probe}}, {r.residual_after_mm});
  if (!o.mesh.empty ())
    saveMesh (o.mesh, r.surface);
  saveReport (selfReportJson (r, o.self, sequence), timer, o.json);
  return 0;
}

/** N-wire mode: PLUS fCal results + the phantom's definition. */
int
runNWire (const CalibrateOptions &o)
{
  PhaseTimer timer;
  timer.start ("loading_s", "Reading " + o.results + " and " + o.config);
  const NWireData data = readFcalNWireData (o.results, o.config);
  timer.stop (std::to_string (data.calibration.size ()) + " calibration, " + std::to_string (data.validation.size ()) +
              " validation frames, " + std::to_string (data.patterns.size ()) + " N patterns");
  timer.start ("calibration_s", "N-wire calibration (cross-validated choice of the setting, linear start, then Ceres)");
  NWireCalibrationResult r;
  try
  {
    r = calibrateNWire (data, o.nwire);
  }
  catch (const std::exception &e)
  {
    throw ToolError (o.results + ": " + e.what ());
  }
  timer.stop (std::to_string (r.ceres_iterations) + " Ceres iterations");
  std::fputs (nwireReportText (r, data, o.nwire).c_str (), stdout);
  warnIfPoorlyConditioned (r.poorly_conditioned, r.conditioning_note);
  for (const auto &w : r.warnings)
    std::fprintf (stderr, "pcl_us_calibrate: warning: %s\n", w.c_str ());
  if (!o.out.empty ())
  {
    timer.start ("saving_s", "Writing " + o.out);
    writeConfig (o.out, {{{"Image", "Probe"}, r.image_to_probe}},
                 {r.validation.points ? r.validation.trimmed_mean_mm : r.calibration.trimmed_mean_mm});
    timer.stop ();
  }
  saveReport (nwireReportJson (r, data, o.nwire), timer, o.json);
  return 0;
}

int
run (const CommandLine &args)
{
  const CalibrateOptions o = parseOptions (args);
  if (o.mode == "self")
    return runSelf (args, o);
  return o.mode == "nwire" ? runNWire (o) : runTarget (o);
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
