// pcl_us_simulate: a freehand sweep over a phantom → PLUS sequence of masks + config (ImageToProbe) + true mesh.
#include "neural_options.h"

#include <pcl_neural_sdf/io/plus_config.h>
#include <pcl_neural_sdf/simulation/sweep_simulator.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <sys/stat.h>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::tools;

namespace
{
std::vector<OptionDoc>
optionDocs ()
{
  const SweepSettings s;
  const SweepCorruption c;
  auto num = [] (double v) {
    std::ostringstream o;
    o << v;
    return o.str ();
  };
  return {
      {"-phantom", true, "vertebra", "sphere | ellipsoid | torus | vertebra | carotid | hip | a closed mesh file (.stl/.ply/.obj/.vtk)"},
      {"-name", true, "<phantom>", "file name stem of the outputs"},
      {"-format", true, "mha", "mha | nrrd"},
      {"-uncompressed", false, "off", "write the image data uncompressed"},
      {"-seed", true, num (double (s.seed)), "random seed"},
      {"-corruption", true, "default", "none | mild | default (then the flags below override)"},
      {"-pixel_spacing", true, num (s.pixel_spacing_mm), "mm per pixel (both axes)"},
      {"-image_size", true, "0,0", "W,H pixels (0 = fit the phantom)"},
      {"-frame_spacing", true, num (s.frame_spacing_mm), "probe travel between frames, mm"},
      {"-standoff", true, num (s.standoff_mm), "probe face above the phantom, mm"},
      {"-tremor", true, num (s.tremor_mm), "hand tremor amplitude, mm"},
      {"-tilt", true, num (s.tilt_deg), "probe tilt amplitude, degrees"},
      {"-frame_rate", true, num (s.frame_rate_hz), "frames per second (timestamps)"},
      {"-views", true, "0:0", "azimuth:roll (degrees) per sweep, comma-separated: one sweep per view, all in one sequence, seeds "
                              "seed, seed+1, ... (e.g. 0:0,90:25,-45:-25; several views make self-calibration possible)"},
      {"-offset", true, "40,-25,60", "phantom position in the tracker frame, mm"},
      {"-jitter", true, num (c.boundary_jitter_mm), "boundary jitter amplitude, mm"},
      {"-holes", true, num (c.dropout_holes_per_frame), "dropout holes per frame (mean)"},
      {"-hole_radius", true, num (c.dropout_radius_mm), "dropout hole radius, mm"},
      {"-speckle", true, num (c.speckle_per_frame), "false-positive blobs per frame (mean)"},
      {"-shadow", true, num (c.shadow_depth_mm), "acoustic shadow: keep this depth below the first boundary, mm (0 = off)"},
      numberOption ("-drop", c.dropped_frame_probability, "probability that a frame is missing", 0, 0.99),
      {"-tracking_noise_mm", true, num (c.tracking_noise_mm), "tracking position noise (std per axis), mm"},
      {"-tracking_noise_deg", true, num (c.tracking_noise_deg), "tracking rotation noise (std), degrees"},
      {"-latency", true, num (c.tracking_latency_s), "tracking latency, s: a frame's pose is the probe's this long before"},
      {"-calibration_error_mm", true, num (c.calibration_error_mm), "error of the written ImageToProbe, mm"},
      {"-calibration_error_deg", true, num (c.calibration_error_deg), "error of the written ImageToProbe, degrees"},
      {"-json", true, "", "write the settings and counts as JSON"},
      {"-h", false, "", "this help"},
  };
}

std::vector<double>
numbers (const std::string &s, std::size_t n, const std::string &option)
{
  const std::vector<double> v = numberList (s, option);
  if (v.size () != n)
    throw ToolError ("option " + option + " needs " + std::to_string (n) + " comma-separated numbers");
  return v;
}

int
run (int argc, char **argv)
{
  const auto docs = optionDocs ();
  rejectUnknown (argc, argv, docs);
  const auto files = positionalArguments (argc, argv, docs);
  if (files.size () != 1)
    throw ToolError ("expected one output folder (see -h)");
  const std::string dir = files[0];
  std::string phantom_name = "vertebra", name, format = "mha", corruption = "default", image_size = "0,0",
              offset = "40,-25,60", json_path;
  parseValue (argc, argv, "-phantom", phantom_name);
  parseValue (argc, argv, "-format", format);
  parseValue (argc, argv, "-corruption", corruption);
  parseValue (argc, argv, "-json", json_path);
  if (format != "mha" && format != "nrrd")
    throw ToolError ("option -format: use mha or nrrd");
  SweepSettings s;
  try
  {
    s.corruption = SweepCorruption::preset (corruption);
  }
  catch (const std::exception &e)
  {
    throw ToolError (e.what ());
  }
  parseValue (argc, argv, "-seed", s.seed);
  parseValue (argc, argv, "-pixel_spacing", s.pixel_spacing_mm);
  parseValue (argc, argv, "-image_size", image_size);
  const auto wh = numbers (image_size, 2, "-image_size");
  s.image_width = int (wh[0]);
  s.image_height = int (wh[1]);
  parseValue (argc, argv, "-frame_spacing", s.frame_spacing_mm);
  parseValue (argc, argv, "-standoff", s.standoff_mm);
  parseValue (argc, argv, "-tremor", s.tremor_mm);
  parseValue (argc, argv, "-tilt", s.tilt_deg);
  parseValue (argc, argv, "-frame_rate", s.frame_rate_hz);
  std::string views_arg = "0:0";
  parseValue (argc, argv, "-views", views_arg);
  std::vector<std::pair<double, double>> views;
  {
    std::stringstream list (views_arg);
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
  }
  parseValue (argc, argv, "-offset", offset);
  const auto off = numbers (offset, 3, "-offset");
  s.phantom_offset_mm = Eigen::Vector3d (off[0], off[1], off[2]);
  auto &c = s.corruption;
  parseValue (argc, argv, "-jitter", c.boundary_jitter_mm);
  parseValue (argc, argv, "-holes", c.dropout_holes_per_frame);
  parseValue (argc, argv, "-hole_radius", c.dropout_radius_mm);
  parseValue (argc, argv, "-speckle", c.speckle_per_frame);
  parseValue (argc, argv, "-shadow", c.shadow_depth_mm);
  parseValue (argc, argv, "-drop", c.dropped_frame_probability);
  parseValue (argc, argv, "-tracking_noise_mm", c.tracking_noise_mm);
  parseValue (argc, argv, "-tracking_noise_deg", c.tracking_noise_deg);
  parseValue (argc, argv, "-latency", c.tracking_latency_s);
  parseValue (argc, argv, "-calibration_error_mm", c.calibration_error_mm);
  parseValue (argc, argv, "-calibration_error_deg", c.calibration_error_deg);

  std::shared_ptr<Phantom> phantom;
  PhaseTimer timer;
  timer.start ("phantom", "Phantom " + phantom_name);
  const auto names = Phantom::builtInNames ();
  const bool built_in = std::find (names.begin (), names.end (), phantom_name) != names.end ();
  try
  {
    phantom = built_in ? Phantom::builtIn (phantom_name) : Phantom::fromMeshFile (phantom_name);
  }
  catch (const std::exception &e)
  {
    throw ToolError (e.what ());
  }
  timer.stop ();
  name = phantom_name.find_last_of ("/.") == std::string::npos ? phantom_name : "phantom";
  parseValue (argc, argv, "-name", name);
  ::mkdir (dir.c_str (), 0755);
  const std::string seq_path = dir + "/" + name + ".igs." + format, cfg_path = dir + "/" + name + "_config.xml",
                    truth_path = dir + "/" + name + "_truth.ply";
  checkWritable (seq_path, {".mha", ".nrrd"});
  checkWritable (cfg_path, {".xml"});
  checkWritable (truth_path, {".ply"});

  timer.start ("simulation", "Simulating the sweep");
  SimulatedSweep sweep;
  try
  {
    std::vector<SweepSettings> sweeps;
    for (std::size_t k = 0; k < views.size (); ++k)
    {
      SweepSettings v = s;
      v.azimuth_deg = views[k].first;
      v.roll_deg = views[k].second;
      v.seed = s.seed + k;
      sweeps.push_back (v);
    }
    sweep = simulateSweeps (*phantom, sweeps);
  }
  catch (const std::exception &e)
  {
    throw ToolError (e.what ());
  }
  timer.stop (std::to_string (views.size ()) + (views.size () == 1 ? " sweep, " : " sweeps, ") +
              std::to_string (sweep.sequence.frames.size ()) + " frames " + std::to_string (sweep.sequence.width) + "x" +
              std::to_string (sweep.sequence.height) + ", " + std::to_string (sweep.dropped_frames) + " dropped");
  timer.start ("writing", "Writing");
  try
  {
    writeTrackedSequence (seq_path, sweep.sequence, !hasSwitch (argc, argv, "-uncompressed"));
    writeConfig (cfg_path, {{{"Image", "Probe"}, sweep.image_to_probe_reported},
                            {{"Reference", "Tracker"}, Eigen::Matrix4d::Identity ()}});
  }
  catch (const std::exception &e)
  {
    throw ToolError (e.what ());
  }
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
