// pcl_neural_surface: point cloud → learned SDF → watertight mesh in the input's frame.
#include "tool_common.h"

#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/surface/neural_implicit_surface.h>

#include <pcl/console/parse.h>
#include <pcl/console/print.h>

#include <cstdio>
#include <iostream>
#include <unistd.h>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::tools;

namespace
{
struct OptionDoc
{
  const char *name;
  bool takes_value;
  std::string default_value;
  const char *help;
};

std::vector<OptionDoc>
optionDocs ()
{
  const NeuralSdfOptions d;
  auto num = [] (double v) {
    std::ostringstream o;
    o << v;
    return o.str ();
  };
  return {
      {"-preset", true, "funsr", "funsr | paper | neural_pull | scc_only | adl_only (applied first; flags below override)"},
      {"-iterations", true, num (d.iterations), "training iterations"},
      {"-batch", true, num (d.batch_size), "queries per iteration"},
      {"-lr", true, num (d.learning_rate), "SDF learning rate (warm-up, then cosine to 0)"},
      {"-warmup", true, num (d.warmup_iterations), "warm-up iterations"},
      {"-disc_lr", true, num (d.disc_learning_rate), "discriminator learning rate"},
      {"-hidden_layers", true, num (d.hidden_layers), "SDF network hidden layers"},
      {"-hidden_width", true, num (d.hidden_width), "SDF network width"},
      {"-skip_layer", true, num (d.skip_layer), "layer taking the input again (negative: none)"},
      {"-knn", true, num (d.knn_k), "sigma = distance to the k-th neighbour"},
      {"-sigma_scale", true, num (d.sigma_scale), "queries ~ p + sigma_scale*sigma*N(0,I)"},
      {"-queries_per_point", true, num (d.queries_per_point), "queries drawn around each point"},
      {"-uniform_queries", true, num (d.uniform_queries), "queries drawn from the uniform lattices"},
      {"-downsample_limit", true, num (double (d.downsample_limit)), "clouds larger than this are downsampled"},
      {"-downsample", true, "fps", "fps (farthest point, 5000+15000) | random"},
      {"-lambda_scc", true, num (d.lambda_scc), "weight of the sign consistency constraint"},
      {"-lambda_adv", true, num (d.lambda_adv), "weight of the adversarial on-surface constraint"},
      {"-no_scc", false, "off", "disable the sign consistency constraint"},
      {"-no_adl", false, "off", "disable the adversarial on-surface constraint"},
      {"-squared_pull", false, "off", "squared pull loss (paper Eq. 4) instead of the distance"},
      {"-resolution", true, num (d.resolution), "marching-cubes cells along the padded box's largest side"},
      {"-padding", true, num (d.padding), "box padding per side, fraction of the largest extent"},
      {"-iso", true, num (d.iso_level), "iso-level of the surface, input units (mm)"},
      {"-band", true, num (d.band_factor), "coarse-to-fine band, in cell diagonals"},
      {"-seed", true, num (double (d.seed)), "random seed (same seed => same mesh on CPU)"},
      {"-device", true, d.device, "cpu | cuda | cuda:N"},
      {"-threads", true, "0", "threads (0 = all cores)"},
      {"-progress", true, "100", "print progress every N iterations"},
      {"-save_model", true, "", "save the learned field (.nsdf) for re-meshing"},
      {"-load_model", true, "", "load a field instead of training (input cloud optional)"},
      {"-json", true, "", "write settings, timings, losses and mesh counts as JSON"},
      {"-v", false, "off", "verbose PCL messages"},
      {"-h", false, "", "this help"},
  };
}

void
printHelp (const char *prog)
{
  std::fprintf (stderr, "Neural implicit surface reconstruction (pull loss + SCC + on-surface adversarial constraint).\n\n");
  std::fprintf (stderr, "Usage: %s input.{pcd,ply,xyz} output.{ply,stl,obj,vtk} [options]\n", prog);
  std::fprintf (stderr, "       %s -load_model field.nsdf output.{ply,stl,obj,vtk} [-resolution N] [-iso F]\n\n", prog);
  std::fprintf (stderr, "The mesh is written in the input cloud's frame and units. Ctrl-C stops training and still writes the\n"
              "mesh of the field learned so far.\n\nOptions (default in brackets):\n");
  for (const auto &o : optionDocs ())
    std::fprintf (stderr, "  %-20s %s [%s]\n", (std::string (o.name) + (o.takes_value ? " X" : "")).c_str (), o.help,
                o.default_value.c_str ());
}

/** Positional arguments: those that are not an option nor an option's value. */
std::vector<std::string>
positionalArguments (int argc, char **argv)
{
  std::vector<std::string> out;
  const auto docs = optionDocs ();
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto it = std::find_if (docs.begin (), docs.end (), [&] (const OptionDoc &o) { return a == o.name; });
    if (it != docs.end ())
    {
      i += it->takes_value ? 1 : 0;
      continue;
    }
    out.push_back (a);
  }
  return out;
}

/** Every occurrence is checked; the last one wins (as when a script appends an override). */
template <typename T>
void
parseValue (int argc, char **argv, const char *name, T &value)
{
  for (int idx = 1; idx < argc; ++idx)
  {
    if (std::string (argv[idx]) != name)
      continue;
    if (idx + 1 >= argc)
      throw ToolError (std::string ("option ") + name + " needs a value");
    std::istringstream s (argv[idx + 1]);
    T v;
    if (!(s >> v) || !s.eof ())
      throw ToolError (std::string ("option ") + name + ": cannot parse '" + argv[idx + 1] + "'");
    value = v;
  }
}

NeuralSdfOptions
parseOptions (int argc, char **argv)
{
  std::string preset = "funsr";
  parseValue (argc, argv, "-preset", preset);
  NeuralSdfOptions o;
  try
  {
    o = NeuralSdfOptions::preset (preset);
  }
  catch (const std::invalid_argument &e)
  {
    throw ToolError (e.what ());
  }
  parseValue (argc, argv, "-iterations", o.iterations);
  parseValue (argc, argv, "-batch", o.batch_size);
  parseValue (argc, argv, "-lr", o.learning_rate);
  parseValue (argc, argv, "-warmup", o.warmup_iterations);
  parseValue (argc, argv, "-disc_lr", o.disc_learning_rate);
  parseValue (argc, argv, "-hidden_layers", o.hidden_layers);
  parseValue (argc, argv, "-hidden_width", o.hidden_width);
  // A smaller network without an explicit skip keeps the skip in its middle.
  if (pcl::console::find_argument (argc, argv, "-skip_layer") < 0 && o.skip_layer > o.hidden_layers)
    o.skip_layer = o.hidden_layers / 2 > 0 ? o.hidden_layers / 2 : -1;
  parseValue (argc, argv, "-skip_layer", o.skip_layer);
  parseValue (argc, argv, "-knn", o.knn_k);
  parseValue (argc, argv, "-sigma_scale", o.sigma_scale);
  parseValue (argc, argv, "-queries_per_point", o.queries_per_point);
  parseValue (argc, argv, "-uniform_queries", o.uniform_queries);
  parseValue (argc, argv, "-downsample_limit", o.downsample_limit);
  std::string ds = o.downsample_method == DownsampleMethod::Random ? "random" : "fps";
  parseValue (argc, argv, "-downsample", ds);
  if (ds != "fps" && ds != "random")
    throw ToolError ("option -downsample: use fps or random, not '" + ds + "'");
  o.downsample_method = ds == "fps" ? DownsampleMethod::FarthestPoint : DownsampleMethod::Random;
  parseValue (argc, argv, "-lambda_scc", o.lambda_scc);
  parseValue (argc, argv, "-lambda_adv", o.lambda_adv);
  if (pcl::console::find_switch (argc, argv, "-no_scc"))
    o.use_scc = false;
  if (pcl::console::find_switch (argc, argv, "-no_adl"))
    o.use_adl = false;
  if (pcl::console::find_switch (argc, argv, "-squared_pull"))
    o.squared_pull = true;
  parseValue (argc, argv, "-resolution", o.resolution);
  parseValue (argc, argv, "-padding", o.padding);
  parseValue (argc, argv, "-iso", o.iso_level);
  parseValue (argc, argv, "-band", o.band_factor);
  parseValue (argc, argv, "-seed", o.seed);
  parseValue (argc, argv, "-device", o.device);
  parseValue (argc, argv, "-threads", o.threads);
  try
  {
    o.validate ();
  }
  catch (const std::invalid_argument &e)
  {
    throw ToolError (e.what ());
  }
  return o;
}

Json
settingsJson (const NeuralSdfOptions &o, const std::string &preset)
{
  Json j;
  j.set ("preset", preset)
      .set ("iterations", o.iterations)
      .set ("batch_size", o.batch_size)
      .set ("learning_rate", o.learning_rate)
      .set ("warmup_iterations", o.warmup_iterations)
      .set ("disc_learning_rate", o.disc_learning_rate)
      .set ("hidden_layers", o.hidden_layers)
      .set ("hidden_width", o.hidden_width)
      .set ("skip_layer", o.skip_layer)
      .set ("knn_k", o.knn_k)
      .set ("sigma_scale", o.sigma_scale)
      .set ("queries_per_point", o.queries_per_point)
      .set ("uniform_queries", o.uniform_queries)
      .set ("downsample_limit", o.downsample_limit)
      .set ("downsample", o.downsample_method == DownsampleMethod::Random ? "random" : "fps")
      .set ("use_scc", o.use_scc)
      .set ("use_adl", o.use_adl)
      .set ("lambda_scc", o.lambda_scc)
      .set ("lambda_adv", o.lambda_adv)
      .set ("squared_pull", o.squared_pull)
      .set ("half_adversarial", o.half_adversarial)
      .set ("resolution", o.resolution)
      .set ("padding", o.padding)
      .set ("iso_level", o.iso_level)
      .set ("band_factor", o.band_factor)
      .set ("seed", static_cast<long> (o.seed))
      .set ("device", o.device)
      .set ("threads", o.threads);
  return j;
}

int
run (int argc, char **argv)
{
  std::vector<std::string> known;
  for (const auto &o : optionDocs ())
    known.push_back (o.name);
  rejectUnknownOptions (argc, argv, known);
  if (pcl::console::find_switch (argc, argv, "-v"))
    pcl::console::setVerbosityLevel (pcl::console::L_DEBUG);

  const NeuralSdfOptions options = parseOptions (argc, argv);
  std::string preset = "funsr", save_model, load_model, json_path;
  int progress_every = 100;
  parseValue (argc, argv, "-preset", preset);
  parseValue (argc, argv, "-save_model", save_model);
  parseValue (argc, argv, "-load_model", load_model);
  parseValue (argc, argv, "-json", json_path);
  parseValue (argc, argv, "-progress", progress_every);

  const auto files = positionalArguments (argc, argv);
  std::string input, output;
  if (files.size () == 2)
  {
    input = files[0];
    output = files[1];
  }
  else if (files.size () == 1 && !load_model.empty ())
    output = files[0];
  else
    throw ToolError ("expected an input cloud and an output mesh (see -h)");

  const std::vector<std::string> mesh_ext{".ply", ".stl", ".obj", ".vtk"};
  checkWritable (output, mesh_ext);
  if (!save_model.empty ())
    checkWritable (save_model, {".nsdf"});
  if (!json_path.empty ())
    checkWritable (json_path, {".json"});

  PhaseTimer timer;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  if (!input.empty ())
  {
    timer.start ("Loading " + input);
    cloud = loadPointCloud (input);
    timer.stop (std::to_string (cloud->size ()) + " points");
  }

  pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
  nis.setOptions (options);
  if (!load_model.empty ())
  {
    timer.start ("Loading field " + load_model);
    try
    {
      nis.setField (NeuralSdfField::load (load_model, options.device));
    }
    catch (const std::exception &e)
    {
      throw ToolError (e.what ());
    }
    nis.setTrainingEnabled (false);
    timer.stop ();
  }

  const bool tty = ::isatty (STDERR_FILENO);
  installInterruptHandler ();
  nis.setProgressCallback (
      [&] (const TrainingProgress &p) {
        std::fprintf (stderr, "%s  iter %6d/%d  loss %.5f  pull %.5f  scc %.5f  adv %.4f  disc %.4f  lr %.2e  ETA %s%s",
                      tty ? "\r" : "", p.iteration, p.iterations, p.loss_total, p.loss_pull, p.loss_scc, p.loss_adv,
                      p.loss_disc, p.learning_rate, formatDuration (p.eta_s).c_str (), tty ? "   " : "\n");
        std::fflush (stderr);
        if (interrupted ())
          std::fprintf (stderr, "\ninterrupted: stopping training at iteration %d, meshing the current field\n",
                        p.iteration);
        return !interrupted ();
      },
      std::max (1, progress_every));

  pcl::PolygonMesh mesh;
  nis.setInputCloud (cloud);
  timer.start (nis.getTrainingEnabled () ? "Reconstructing (sampling, training, meshing)\n" : "Meshing");
  try
  {
    nis.reconstruct (mesh);
  }
  catch (const std::exception &e)
  {
    if (tty)
      std::fprintf (stderr, "\n");
    throw ToolError ((input.empty () ? std::string ("") : input + ": ") + e.what ());
  }
  if (tty && nis.getTrainingEnabled ())
    std::fprintf (stderr, "\n");
  timer.stop ();
  const auto &tr = nis.getTrainingReport ();
  const auto &mr = nis.getMeshingReport ();
  if (nis.getTrainingEnabled ())
  {
    std::fprintf (stderr, "  sampling: ");
    std::fprintf (stderr, "%.3f s", tr.sampling_s);
    std::fprintf (stderr, " (%zu points used of %zu, %zu queries)\n  training: ", tr.training_points, tr.input_points,
                tr.num_queries);
    std::fprintf (stderr, "%.3f s", tr.training_s);
    std::fprintf (stderr, " (%d iterations, %.1f ms each%s)\n", tr.iterations_run,
                tr.iterations_run ? 1e3 * tr.training_s / tr.iterations_run : 0.0, tr.stopped_early ? ", stopped early" : "");
  }
  std::fprintf (stderr, "  meshing:  ");
  std::fprintf (stderr, "%.3f s", nis.getMeshingSeconds ());
  std::fprintf (stderr, " (grid %dx%dx%d, %zu field evaluations, marching cubes %.3f s)\n", mr.dims[0], mr.dims[1], mr.dims[2],
              mr.evaluations, mr.marching_s);

  const MeshTopology topo = computeMeshTopology (mesh);
  std::fprintf (stderr, "Mesh: %zu vertices, %zu triangles, %zu component(s), genus %ld, %s\n", topo.vertices, topo.faces,
              topo.components, topo.genus, topo.watertight ? "watertight" : "NOT watertight");

  timer.start ("Saving " + output);
  saveMesh (output, mesh);
  timer.stop ();
  if (!save_model.empty ())
  {
    timer.start ("Saving field " + save_model);
    try
    {
      nis.getField ().save (save_model);
    }
    catch (const std::exception &e)
    {
      throw ToolError (e.what ());
    }
    timer.stop ();
  }
  if (!json_path.empty ())
  {
    Json timings, losses, counts, j;
    timings.set ("sampling_s", tr.sampling_s).set ("training_s", tr.training_s).set ("meshing_s", nis.getMeshingSeconds ());
    for (const auto &kv : timer.phases ())
      if (kv.first.rfind ("Loading", 0) == 0)
        timings.set ("loading_s", kv.second);
    losses.set ("total", tr.last.loss_total)
        .set ("pull", tr.last.loss_pull)
        .set ("scc", tr.last.loss_scc)
        .set ("adversarial", tr.last.loss_adv)
        .set ("discriminator", tr.last.loss_disc);
    counts.set ("input_points", tr.input_points)
        .set ("training_points", tr.training_points)
        .set ("queries", tr.num_queries)
        .set ("iterations_run", tr.iterations_run)
        .set ("stopped_early", tr.stopped_early)
        .set ("mesh_vertices", topo.vertices)
        .set ("mesh_faces", topo.faces)
        .set ("components", topo.components)
        .set ("genus", topo.genus)
        .set ("watertight", topo.watertight)
        .set ("field_evaluations", mr.evaluations);
    j.set ("tool", "pcl_neural_surface").set ("input", input).set ("output", output);
    j.set ("settings", settingsJson (options, preset)).set ("timings", timings).set ("final_losses", losses);
    j.set ("counts", counts);
    saveText (json_path, j.str () + "\n");
    std::fprintf (stderr, "Wrote %s\n", json_path.c_str ());
  }
  return 0;
}
} // namespace

int
main (int argc, char **argv)
{
  if (argc < 2 || pcl::console::find_switch (argc, argv, "-h") || pcl::console::find_switch (argc, argv, "--help"))
  {
    printHelp (argv[0]);
    return argc < 2 ? 1 : 0;
  }
  try
  {
    return run (argc, argv);
  }
  catch (const std::exception &e)
  {
    std::fprintf (stderr, "pcl_neural_surface: error: %s\n", e.what ());
    return 1;
  }
}
