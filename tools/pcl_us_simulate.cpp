// pcl_us_simulate: a freehand sweep over a phantom → PLUS sequence of masks + config (ImageToProbe) + true mesh.
#include "cli/neural_options.h"
#include "cli/option_table.h"

#include <pcl_neural_sdf/io/plus_config.h>
#include <pcl_neural_sdf/simulation/sweep_simulator.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <sys/stat.h>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::cli;

namespace
{
/** Every option of the tool, parsed once; the sweep's settings are the library's SweepSettings. */
struct SimulateOptions
{
  std::string phantom = "vertebra", name, format = "mha", corruption = "default", image_size = "0,0", views = "0:0",
              offset = "40,-25,60", json;
  double scale = 1;
  bool uncompressed = false;
  SweepSettings sweep;
};

const OptionTable<SimulateOptions> &
optionTable ()
{
  using O = SimulateOptions;
  static const OptionTable<O> t = [] {
    using C = SweepCorruption;
    OptionTable<C> corruption;
    corruption.number ("-jitter", &C::boundary_jitter_mm, "boundary jitter amplitude, mm", 0, 1e3, "")
        .number ("-holes", &C::dropout_holes_per_frame, "dropout holes per frame (mean)", 0, 1e4, "")
        .number ("-hole_radius", &C::dropout_radius_mm, "dropout hole radius, mm", 0, 1e4, "")
        .number ("-speckle", &C::speckle_per_frame, "false-positive blobs per frame (mean)", 0, 1e4, "")
        .number ("-shadow", &C::shadow_depth_mm, "acoustic shadow: keep this depth below the first boundary, mm (0 = off)", 0, 1e6, "")
        .number ("-drop", &C::dropped_frame_probability, "probability that a frame is missing", 0, 0.99, "")
        .number ("-tracking_noise_mm", &C::tracking_noise_mm, "tracking position noise (std per axis), mm", 0, 1e3, "")
        .number ("-tracking_noise_deg", &C::tracking_noise_deg, "tracking rotation noise (std), degrees", 0, 180, "")
        .number ("-tracking_drift_mm", &C::tracking_drift_mm, "EM field distortion: smooth position error over the probe's position (std per axis), mm", 0, 1e3, "")
        .number ("-tracking_drift_deg", &C::tracking_drift_deg, "EM field distortion: smooth rotation error (std per axis), degrees", 0, 180, "")
        .number ("-tracking_drift_scale", &C::tracking_drift_scale_mm, "wavelength of the distortion field, mm", 1e-3, 1e6, "")
        .number ("-latency", &C::tracking_latency_s, "tracking latency, s: a frame's pose is the probe's this long before", -10, 10, "")
        .number ("-calibration_error_mm", &C::calibration_error_mm, "error of the written ImageToProbe, mm", 0, 1e3, "")
        .number ("-calibration_error_deg", &C::calibration_error_deg, "error of the written ImageToProbe, degrees", 0, 180, "");
    using S = SweepSettings;
    OptionTable<S> sweep;
    sweep.number ("-seed", &S::seed, "random seed", 0, 9e15, "")
        .number ("-pixel_spacing", &S::pixel_spacing_mm, "mm per pixel (both axes)", 1e-3, 100, "")
        .number ("-frame_spacing", &S::frame_spacing_mm, "probe travel between frames, mm", 1e-3, 1e3, "")
        .number ("-standoff", &S::standoff_mm, "probe face above the phantom, mm", 0, 1e4, "")
        .number ("-tremor", &S::tremor_mm, "hand tremor amplitude, mm", 0, 1e3, "")
        .number ("-tilt", &S::tilt_deg, "probe tilt amplitude, degrees", 0, 90, "")
        .number ("-frame_rate", &S::frame_rate_hz, "frames per second (timestamps)", 1e-3, 1e6, "");
    OptionTable<O> t;
    t.text ("-phantom", &O::phantom, "sphere | ellipsoid | torus | vertebra | carotid | hip | atlas | atlas_thin | sacrum | scapula | bracket | plate | a closed mesh file (.stl/.ply/.obj/.vtk): closed and consistently oriented, checked on load", "")
        .number ("-scale", &O::scale, "the phantom scaled by this factor about its centre (its frame's origin)", 1e-3, 1e3, "")
        .custom ({"-name", true, "<phantom>", "file name stem of the outputs"}, [] (const CommandLine &a, O &o) { a.get ("-name", o.name); })
        .choice ("-format", &O::format, "mha | nrrd", {{"mha", "mha"}, {"nrrd", "nrrd"}}, "")
        .flag ("-uncompressed", &O::uncompressed, true, "write the image data uncompressed")
        .custom (choiceOption ("-corruption", "default", "none | mild | default (then the flags below override)",
                               {"none", "mild", "default"}),
                 [] (const CommandLine &a, O &o) {  // before the flags that override it (the table's order)
                   a.get ("-corruption", o.corruption);
                   o.sweep.corruption = SweepCorruption::preset (o.corruption);
                 })
        .nested (&O::sweep, sweep)
        .text ("-image_size", &O::image_size, "W,H pixels (0 = fit the phantom)", "")
        .text ("-views", &O::views, "azimuth:roll (degrees) per sweep, comma-separated: one sweep per view, all in one "
                                    "sequence, seeds seed, seed+1, ... (e.g. 0:0,90:25,-45:-25; several views make "
                                    "self-calibration possible)", "")
        .text ("-offset", &O::offset, "phantom position in the tracker frame, mm", "")
        .nested (&O::sweep, OptionTable<S> ().nested (&S::corruption, corruption))
        .text ("-json", &O::json, "write the settings and counts as JSON", "");
    return t;
  }();
  return t;
}

std::vector<OptionDoc>
optionDocs ()
{
  auto docs = optionTable ().docs (SimulateOptions ());
  docs.push_back ({"-h", false, "", "this help"});
  return docs;
}

std::vector<double>
numbers (const std::string &s, std::size_t n, const std::string &option)
{
  const std::vector<double> v = numberList (s, option);
  if (v.size () != n)
    throw ToolError ("option " + option + " needs " + std::to_string (n) + " comma-separated numbers");
  return v;
}

/** "azimuth:roll,…" → one (azimuth, roll) in degrees per sweep. */
std::vector<std::pair<double, double>>
parseViews (const std::string &text)
{
  std::vector<std::pair<double, double>> views;
  std::stringstream list (text);
  std::string item;
  while (std::getline (list, item, ','))
  {
    double a = 0, r = 0;
    char colon = 0, rest = 0;
    std::istringstream is (item);
    if (!(is >> a >> colon >> r) || colon != ':' || (is >> rest) || !std::isfinite (a) || !std::isfinite (r))
      throw ToolError ("option -views: '" + item + "' is not azimuth:roll in degrees");
    views.emplace_back (a, r);
  }
  if (views.empty ())
    throw ToolError ("option -views: no view given");
  return views;
}

int
run (const CommandLine &args)
{
  const auto &files = args.positional ();
  if (files.size () != 1)
    throw ToolError ("expected one output folder (see -h)");
  const std::string dir = files[0];
  SimulateOptions o;
  optionTable ().parse (args, o);
  SweepSettings &s = o.sweep;
  const auto wh = numbers (o.image_size, 2, "-image_size");
  s.image_width = int (wh[0]);
  s.image_height = int (wh[1]);
  const auto views = parseViews (o.views);
  const auto off = numbers (o.offset, 3, "-offset");
  s.phantom_offset_mm = Eigen::Vector3d (off[0], off[1], off[2]);
  const auto &c = s.corruption;
  const std::string &phantom_name = o.phantom, &format = o.format, &json_path = o.json, &views_arg = o.views;

  std::shared_ptr<Phantom> phantom;
  PhaseTimer timer;
  timer.start ("phantom", "Phantom " + phantom_name);
  const auto names = Phantom::builtInNames ();
  const bool built_in = std::find (names.begin (), names.end (), phantom_name) != names.end ();
  phantom = built_in ? Phantom::builtIn (phantom_name) : Phantom::fromMeshFile (phantom_name);
  if (o.scale != 1)
    phantom = Phantom::scaled (phantom, o.scale);
  timer.stop ();
  const std::string name = !o.name.empty () ? o.name : phantom_name.find_last_of ("/.") == std::string::npos ? phantom_name : "phantom";
  ::mkdir (dir.c_str (), 0755);
  const std::string seq_path = dir + "/" + name + ".igs." + format, cfg_path = dir + "/" + name + "_config.xml",
                    truth_path = dir + "/" + name + "_truth.ply";
  checkWritable (seq_path, {".mha", ".nrrd"});
  checkWritable (cfg_path, {".xml"});
  checkWritable (truth_path, {".ply"});

  timer.start ("simulation", "Simulating the sweep");
  std::vector<SweepSettings> sweeps;
  for (std::size_t k = 0; k < views.size (); ++k)
  {
    SweepSettings v = s;
    v.azimuth_deg = views[k].first;
    v.roll_deg = views[k].second;
    v.seed = s.seed + k;
    sweeps.push_back (v);
  }
  const SimulatedSweep sweep = simulateSweeps (*phantom, sweeps);
  timer.stop (std::to_string (views.size ()) + (views.size () == 1 ? " sweep, " : " sweeps, ") +
              std::to_string (sweep.sequence.frames.size ()) + " frames " + std::to_string (sweep.sequence.width) + "x" +
              std::to_string (sweep.sequence.height) + ", " + std::to_string (sweep.dropped_frames) + " dropped");
  timer.start ("writing", "Writing");
  writeTrackedSequence (seq_path, sweep.sequence, !o.uncompressed);
  writeConfig (cfg_path, {{{"Image", "Probe"}, sweep.image_to_probe_reported},
                          {{"Reference", "Tracker"}, Eigen::Matrix4d::Identity ()}});
  saveMesh (truth_path, sweep.ground_truth);
  timer.stop ();
  std::fprintf (stderr, "Sequence:     %s\nConfig:       %s (ImageToProbe%s)\nGround truth: %s (tracker frame, mm)\n",
                seq_path.c_str (), cfg_path.c_str (), c.calibration_error_mm > 0 || c.calibration_error_deg > 0 ? ", with calibration error" : "",
                truth_path.c_str ());
  if (!json_path.empty ())
  {
    Json j;
    j.set ("tool", "pcl_us_simulate").set ("phantom", phantom->name ()).set ("sequence", seq_path).set ("config", cfg_path);
    j.set ("ground_truth", truth_path).set ("frames", sweep.sequence.frames.size ()).set ("dropped_frames", sweep.dropped_frames);
    j.set ("image_width", sweep.sequence.width).set ("image_height", sweep.sequence.height).set ("seed", long (s.seed));
    j.set ("expected_genus", phantom->expectedGenus ()).set ("views", views_arg);
    saveJson (json_path, j);
  }
  return 0;
}
} // namespace

int
main (int argc, char **argv)
{
  const ToolHelp help{"Freehand ultrasound sweep simulator: a linear probe swept over a phantom; each mask is the phantom cut\n"
                      "by the image plane, with seeded ultrasound-like corruption and tracking noise.",
                      {"output_folder [options]"},
                      "Writes <name>.igs.mha (PLUS sequence: masks, ProbeToTracker, timestamps), <name>_config.xml\n"
                      "(ImageToProbe) and <name>_truth.ply (the exact surface, tracker frame).",
                      optionDocs ()};
  return toolMain (argc, argv, "pcl_us_simulate", help, run);
}
