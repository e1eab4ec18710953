#include "neural_options.h"

#include <algorithm>
#include <cstdio>
#include <thread>
#include <unistd.h>

namespace pcl_neural_sdf
{
namespace tools
{
namespace
{
/** The names of a two-valued setting's values, in one place for the help, the parser and the JSON. */
template <typename E>
struct Choices
{
  E first, second;
  const char *first_name, *second_name;
  const char *name (E v) const { return v == first ? first_name : second_name; }
  /** The value `flag` names (default `current`); a clear error for any other word. */
  E parse (int argc, char **argv, const std::string &flag, E current) const
  {
    std::string word = name (current);
    parseValue (argc, argv, flag, word);
    if (word == first_name)
      return first;
    if (word == second_name)
      return second;
    throw ToolError ("option " + flag + ": use " + first_name + " or " + second_name + ", not '" + word + "'");
  }
};
const Choices<DownsampleMethod> kDownsample{DownsampleMethod::FarthestPoint, DownsampleMethod::Random, "fps", "random"};
const Choices<DiscriminatorInit> kDiscInit{DiscriminatorInit::Reference, DiscriminatorInit::Default, "reference", "default"};
const Choices<AdversarialSamples> kAdlSamples{AdversarialSamples::Queries, AdversarialSamples::Projected, "queries", "projected"};
} // namespace

std::vector<OptionDoc>
neuralOptionDocs ()
{
  // The defaults shown are those of the preset a plain run gets on a CPU (auto = fast).
  const NeuralSdfOptions d = NeuralSdfOptions::preset ("auto");
  // Every learner setting depends on the preset: Slicer leaves it unset unless the user types a value (true below).
  const bool P = true;
  return {
      choiceOption ("-preset", "auto", "auto (fast on cpu, funsr on cuda) | fast | funsr | paper | neural_pull | scc_only | adl_only; applied first, flags below override; [defaults] below are fast's",
                    {"auto", "fast", "funsr", "paper", "neural_pull", "scc_only", "adl_only"}),
      integerOption ("-iterations", d.iterations, "training iterations", 1, 1e9, P),
      integerOption ("-batch", d.batch_size, "queries per iteration", 1, 1e7, P),
      numberOption ("-lr", d.learning_rate, "SDF learning rate (warm-up, then cosine to 0)", 1e-9, 1, P),
      integerOption ("-warmup", d.warmup_iterations, "warm-up iterations", 0, 1e9, P),
      numberOption ("-disc_lr", d.disc_learning_rate, "discriminator learning rate", 0, 1, P),
      integerOption ("-hidden_layers", d.hidden_layers, "SDF network hidden layers", 1, 64, P),
      integerOption ("-hidden_width", d.hidden_width, "SDF network width", 1, 4096, P),
      integerOption ("-skip_layer", d.skip_layer, "layer taking the input again (negative: none; middle if -hidden_layers is below it)", -1, 64, P),
      integerOption ("-disc_width", d.disc_width, "discriminator width", 1, 4096, P),
      integerOption ("-disc_layers", d.disc_hidden_layers, "discriminator hidden layers", 0, 64, P),
      choiceOption ("-disc_init", kDiscInit.name (d.disc_init), "reference (SPEC 2; saturated, see docs/method.md) | default (LibTorch's)", {"reference", "default"}, P),
      choiceOption ("-adl_samples", kAdlSamples.name (d.adversarial_samples), "queries (reference: s at every query) | projected (s at the pulled queries, on the surface)", {"queries", "projected"}, P),
      integerOption ("-plateau", d.plateau_window, "convergence detection window, steps (0 = off; then a final decay over one window)", 0, 1e9, P),
      numberOption ("-plateau_tol", d.plateau_tolerance, "relative pull-loss improvement per window below which training ends", 0, 1, P),
      integerOption ("-knn", d.knn_k, "sigma = distance to the k-th neighbour", 1, 10000, P),
      numberOption ("-sigma_scale", d.sigma_scale, "queries ~ p + sigma_scale*sigma*N(0,I)", 0, 100, P),
      integerOption ("-queries_per_point", d.queries_per_point, "queries drawn around each point", 1, 10000, P),
      integerOption ("-uniform_queries", d.uniform_queries, "queries drawn from the uniform lattices", 0, 1e8, P),
      integerOption ("-downsample_limit", double (d.downsample_limit), "clouds larger than this are downsampled", 1, 1e9, P),
      choiceOption ("-downsample", kDownsample.name (d.downsample_method), "fps (farthest point, 5000+15000) | random", {"fps", "random"}, P),
      numberOption ("-lambda_scc", d.lambda_scc, "weight of the sign consistency constraint", 0, 1000, P),
      numberOption ("-lambda_adv", d.lambda_adv, "weight of the adversarial on-surface constraint", 0, 1000, P),
      {"-no_scc", false, "off", "disable the sign consistency constraint"},
      {"-no_adl", false, d.use_adl ? "off" : "on", "disable the adversarial on-surface constraint"},
      {"-adl", false, d.use_adl ? "on" : "off", "enable the adversarial on-surface constraint"},
      {"-squared_pull", false, "off", "squared pull loss (paper Eq. 4) instead of the distance"},
      integerOption ("-resolution", d.resolution, "marching-cubes cells along the padded box's largest side", 8, 2048, P),
      numberOption ("-padding", d.padding, "box padding per side, fraction of the largest extent", 0, 1, P),
      numberOption ("-iso", d.iso_level, "iso-level of the surface, input units (mm)", -1e6, 1e6, P),
      numberOption ("-band", d.band_factor, "coarse-to-fine band, in cell diagonals", 0.01, 100, P),
      integerOption ("-seed", double (d.seed), "random seed (same seed => same mesh on CPU)", 0, 9e15),
      {"-device", true, d.device, "cpu | cuda | cuda:N"},
      integerOption ("-threads", 0, "threads (0 = all cores)", 0, 1024),
  };
}

NeuralSdfOptions
parseNeuralOptions (int argc, char **argv, const std::string &default_preset, std::string *resolved_preset)
{
  std::string preset = default_preset, device = NeuralSdfOptions ().device;
  parseValue (argc, argv, "-preset", preset);
  parseValue (argc, argv, "-device", device);
  if (preset == "auto")
    preset = NeuralSdfOptions::defaultPreset (device);
  if (resolved_preset)
    *resolved_preset = preset;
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
  if (o.skip_layer > o.hidden_layers)
    o.skip_layer = o.hidden_layers / 2 > 0 ? o.hidden_layers / 2 : -1;
  parseValue (argc, argv, "-skip_layer", o.skip_layer);
  parseValue (argc, argv, "-disc_width", o.disc_width);
  parseValue (argc, argv, "-disc_layers", o.disc_hidden_layers);
  o.disc_init = kDiscInit.parse (argc, argv, "-disc_init", o.disc_init);
  o.adversarial_samples = kAdlSamples.parse (argc, argv, "-adl_samples", o.adversarial_samples);
  parseValue (argc, argv, "-plateau", o.plateau_window);
  parseValue (argc, argv, "-plateau_tol", o.plateau_tolerance);
  parseValue (argc, argv, "-knn", o.knn_k);
  parseValue (argc, argv, "-sigma_scale", o.sigma_scale);
  parseValue (argc, argv, "-queries_per_point", o.queries_per_point);
  parseValue (argc, argv, "-uniform_queries", o.uniform_queries);
  parseValue (argc, argv, "-downsample_limit", o.downsample_limit);
  o.downsample_method = kDownsample.parse (argc, argv, "-downsample", o.downsample_method);
  parseValue (argc, argv, "-lambda_scc", o.lambda_scc);
  parseValue (argc, argv, "-lambda_adv", o.lambda_adv);
  if (hasSwitch (argc, argv, "-no_scc"))
    o.use_scc = false;
  if (hasSwitch (argc, argv, "-adl") && hasSwitch (argc, argv, "-no_adl"))
    throw ToolError ("options -adl and -no_adl contradict each other");
  if (hasSwitch (argc, argv, "-adl"))
    o.use_adl = true;
  if (hasSwitch (argc, argv, "-no_adl"))
    o.use_adl = false;
  if (hasSwitch (argc, argv, "-squared_pull"))
    o.squared_pull = true;
  parseValue (argc, argv, "-resolution", o.resolution);
  parseValue (argc, argv, "-padding", o.padding);
  parseValue (argc, argv, "-iso", o.iso_level);
  parseValue (argc, argv, "-band", o.band_factor);
  parseValue (argc, argv, "-seed", o.seed);
  parseValue (argc, argv, "-device", o.device);
  parseValue (argc, argv, "-threads", o.threads);
  {
    const unsigned cores = std::max (1u, std::thread::hardware_concurrency ());
    if (o.threads > int (4 * cores))
      throw ToolError ("option -threads: " + std::to_string (o.threads) + " is more than 4 x the " + std::to_string (cores) +
                       " cores (0 = all cores)");
  }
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
      .set ("disc_width", o.disc_width)
      .set ("disc_hidden_layers", o.disc_hidden_layers)
      .set ("disc_init", kDiscInit.name (o.disc_init))
      .set ("adl_samples", kAdlSamples.name (o.adversarial_samples))
      .set ("plateau_window", o.plateau_window)
      .set ("plateau_tolerance", o.plateau_tolerance)
      .set ("knn_k", o.knn_k)
      .set ("sigma_scale", o.sigma_scale)
      .set ("queries_per_point", o.queries_per_point)
      .set ("uniform_queries", o.uniform_queries)
      .set ("downsample_limit", o.downsample_limit)
      .set ("downsample", kDownsample.name (o.downsample_method))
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

ProgressCallback
progressPrinter ()
{
  const bool tty = ::isatty (STDERR_FILENO);
  return [tty] (const TrainingProgress &p) {
    std::fprintf (stderr, "%s  iter %6d/%d  loss %.5f  pull %.5f  scc %.5f  adv %.4f  disc %.4f  lr %.2e  ETA %s%s",
                  tty ? "\r" : "", p.iteration, p.iterations, p.loss_total, p.loss_pull, p.loss_scc, p.loss_adv,
                  p.loss_disc, p.learning_rate, formatDuration (p.eta_s).c_str (), tty ? "   " : "\n");
    if (tty && p.iteration == p.iterations)
      std::fprintf (stderr, "\n");
    if (interrupted ())
      std::fprintf (stderr, "\ninterrupted: stopping training at iteration %d, meshing the current field\n", p.iteration);
    std::fflush (stderr);
    return !interrupted ();
  };
}

std::vector<std::string>
meshExtensions ()
{
  return {".ply", ".stl", ".obj", ".vtk"};
}

MeshTopology
reportReconstruction (const pcl::NeuralImplicitSurface<pcl::PointXYZ> &nis, const pcl::PolygonMesh &mesh)
{
  const auto &tr = nis.getTrainingReport ();
  const auto &mr = nis.getMeshingReport ();
  if (nis.getTrainingEnabled ())
  {
    std::fprintf (stderr, "  sampling: %.3f s (%zu points used of %zu, %zu queries)\n", tr.sampling_s, tr.training_points,
                  tr.input_points, tr.num_queries);
    std::fprintf (stderr, "  training: %.3f s (%d iterations, %.1f ms each%s%s)\n", tr.training_s, tr.iterations_run,
                  tr.iterations_run ? 1e3 * tr.training_s / tr.iterations_run : 0.0, tr.stopped_early ? ", stopped early" : "",
                  tr.converged_at ? (", converged at " + std::to_string (tr.converged_at)).c_str () : "");
  }
  std::fprintf (stderr, "  meshing:  %.3f s (grid %dx%dx%d, %zu field evaluations, marching cubes %.3f s)\n",
                nis.getMeshingSeconds (), mr.dims[0], mr.dims[1], mr.dims[2], mr.evaluations, mr.marching_s);
  return reportMesh (mesh);
}

void
addReconstructionJson (Json &j, const pcl::NeuralImplicitSurface<pcl::PointXYZ> &nis, const MeshTopology &topo,
                       const PhaseTimer &timer)
{
  const auto &tr = nis.getTrainingReport ();
  const auto &mr = nis.getMeshingReport ();
  Json timings, losses, counts;
  timings.set ("sampling_s", tr.sampling_s).set ("training_s", tr.training_s).set ("meshing_s", nis.getMeshingSeconds ());
  // The tool's own phases (loading, reconstruction, saving) as measured around the calls.
  for (const auto &kv : timer.phases ())
    timings.set (kv.first, kv.second);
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
      .set ("converged_at", tr.converged_at)
      .set ("field_evaluations", mr.evaluations);
  addTopologyJson (counts, topo);
  j.set ("timings", timings).set ("final_losses", losses).set ("counts", counts);
}

} // namespace tools
} // namespace pcl_neural_sdf
