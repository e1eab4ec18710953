#include <pcl_neural_sdf/sdf/sdf_presets.h>

#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
/** The reference implementation's settings: everything SdfOptions{} (the grid) sets otherwise. */
SdfOptions
funsr ()
{
  SdfOptions o;
  o.field = FieldType::Mlp;
  o.sampling.knn_k = 50;
  o.sampling.queries_per_point = 20;
  o.sampling.uniform_queries = 30000;
  o.sampling.downsample_method = DownsampleMethod::FarthestPoint;
  o.losses.use_adl = true;
  o.schedule.iterations = 15000;
  o.schedule.learning_rate = 1e-3;
  o.schedule.warmup_iterations = 1000;
  o.meshing.resolution = 256;
  o.meshing.band_factor = 1.5;
  o.meshing.fill_cavities = false;
  o.meshing.min_piece_volume = 0;
  // A network's warm start (-warm_start) builds its occupancy distance with one closing and blur, none chosen by
  // topology: the values it was measured with (docs/changelog.md, "The warm start and half SCC").
  o.grid.init_blur = 3.0;
  o.grid.close = 1.0;
  o.grid.close_min = -1.0;
  o.grid.blur_min = -1.0;
  o.grid.sweep_blur = 1.0;
  return o;
}

SdfOptions
paper ()
{
  SdfOptions o = funsr ();
  o.schedule.iterations = 20000;
  o.losses.lambda_scc = 0.01;
  o.losses.lambda_adv = 0.01;
  o.sampling.queries_per_point = 25;
  o.losses.squared_pull = true;
  o.losses.half_adversarial = true;
  o.sampling.downsample_limit = 70000;
  o.sampling.downsample_method = DownsampleMethod::Random;
  return o;
}

/** The pull loss and SCC on a network of 1/8 the reference's cost, a whole warm-up + cosine schedule over 800 steps
  * (the fewest that kept the right components and genus over the learner seeds; shorter ones close the vertebra's
  * foramen or leave a crumb), random downsampling, a coarser mesh. OSC-ADL is off: the reference's discriminator is
  * saturated (inert, yet a large share of a step), and an active one made every measured phantom worse
  * (docs/method.md, "The on-surface constraint reformulated"); its settings are those -adl turns on. */
SdfOptions
smallNetwork ()
{
  SdfOptions o = funsr ();
  o.network.hidden_layers = 4;
  o.network.hidden_width = 128;
  o.network.skip_layer = 2;
  o.losses.use_adl = false;
  o.discriminator.hidden_layers = 2;
  o.discriminator.width = 64;
  o.discriminator.init = DiscriminatorInit::Default;
  o.losses.adversarial_samples = AdversarialSamples::Projected;
  o.schedule.iterations = 800;
  o.schedule.warmup_iterations = 80;
  o.schedule.learning_rate = 2e-3;
  o.sampling.downsample_method = DownsampleMethod::Random;
  o.meshing.resolution = 192;
  o.meshing.band_factor = 1.0;
  o.meshing.fill_cavities = true;
  return o;
}

SdfOptions
byName (const std::string &name)
{
  if (name == "grid")
    return SdfOptions ();
  if (name == "small_network")
    return smallNetwork ();
  if (name == "paper")
    return paper ();
  SdfOptions o = funsr ();
  if (name == "neural_pull")
    o.losses.use_scc = o.losses.use_adl = false;
  else if (name == "scc_only")
    o.losses.use_adl = false;
  else if (name == "adl_only")
    o.losses.use_scc = false;
  return o;
}

bool
onCuda (const std::string &device)
{
  return device.rfind ("cuda", 0) == 0;
}
} // namespace

const std::vector<SdfPresets::Entry> &
SdfPresets::entries ()
{
  static const std::vector<Entry> e{
      {"auto", "grid on a CPU (small_network where the cloud encloses no volume), funsr on CUDA"},
      {"grid", "the pull loss and SCC on an SDF grid, warm-started from the cloud's occupancy: seconds on a CPU"},
      {"small_network", "the pull loss and SCC on a 4x128 network, 800 steps: minutes on a CPU"},
      {"funsr", "the reference code: 8x256 network, pull + SCC + OSC-ADL, 15000 steps (a GPU's)"},
      {"paper", "the paper's text: squared pull loss, 1/2 factors, lambdas 0.01, 20000 steps"},
      {"neural_pull", "funsr with the pull loss only (Neural-Pull)"},
      {"scc_only", "funsr without OSC-ADL"},
      {"adl_only", "funsr without SCC"}};
  return e;
}

std::vector<std::string>
SdfPresets::names ()
{
  std::vector<std::string> n;
  for (const auto &e : entries ())
    n.push_back (e.name);
  return n;
}

std::string
SdfPresets::resolve (const std::string &name, const std::string &device)
{
  if (name == "auto")
    return onCuda (device) ? "funsr" : "grid";
  for (const auto &e : entries ())
    if (e.name == name)
      return name;
  std::string known;
  for (const auto &e : entries ())
    known += (known.empty () ? "" : ", ") + e.name;
  throw std::invalid_argument ("unknown preset '" + name + "' (known: " + known + ")");
}

SdfOptions
SdfPresets::get (const std::string &name, const std::string &device)
{
  SdfOptions o = byName (resolve (name, device));
  o.device = device;
  return o;
}

std::string
SdfPresets::fallback (const std::string &name, const std::string &device)
{
  resolve (name, device);  // an unknown name is refused here too
  return name == "auto" && !onCuda (device) ? "small_network" : "";
}

std::optional<SdfOptions>
SdfPresets::fallbackOptions (const std::string &name, const std::string &device)
{
  const std::string f = fallback (name, device);
  if (f.empty ())
    return std::nullopt;
  return get (f, device);
}

} // namespace pcl_neural_sdf
