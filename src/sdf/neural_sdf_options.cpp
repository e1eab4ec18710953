#include <pcl_neural_sdf/sdf/neural_sdf_options.h>

#include <cmath>
#include <stdexcept>

namespace pcl_neural_sdf
{
NeuralSdfOptions
NeuralSdfOptions::preset (const std::string &name)
{
  NeuralSdfOptions o;
  if (name == "funsr")
    return o;
  if (name == "paper")
  {
    o.iterations = 20000;
    o.lambda_scc = 0.01;
    o.lambda_adv = 0.01;
    o.queries_per_point = 25;
    o.squared_pull = true;
    o.half_adversarial = true;
    o.downsample_limit = 70000;
    o.downsample_method = DownsampleMethod::Random;
    return o;
  }
  if (name == "neural_pull")
  {
    o.use_scc = false;
    o.use_adl = false;
    return o;
  }
  if (name == "scc_only")
  {
    o.use_adl = false;
    return o;
  }
  if (name == "adl_only")
  {
    o.use_scc = false;
    return o;
  }
  if (name == "fast")
  {
    // The CPU fast path (docs/method.md): the same pull loss and SCC on a network of 1/8 the reference's
    // cost, a short whole schedule, random downsampling, a coarser mesh.
    // OSC-ADL is off: the reference's discriminator is saturated (inert, yet a large share of a step), and an
    // active one (-disc_init default, at the queries or the pulled queries) made every measured phantom worse
    // (docs/method.md, "The on-surface constraint reformulated").
    o.hidden_layers = 4;
    o.hidden_width = 128;
    o.skip_layer = 2;
    o.use_adl = false;
    o.disc_hidden_layers = 2;
    o.disc_width = 64;
    o.disc_init = DiscriminatorInit::Default;
    o.adversarial_samples = AdversarialSamples::Projected;
    // A whole warm-up + cosine schedule over 800 steps: the fewest that kept the right components and genus over the
    // learner seeds (shorter ones close the vertebra's foramen or leave a crumb); longer with the rate still high is
    // worse (docs/benchmarks.md, "Like for like on the majority-vote input"; docs/method.md).
    o.iterations = 800;
    o.warmup_iterations = 80;
    o.learning_rate = 2e-3;  // convergence detection (plateau_window) stays off, as in the reference
    o.downsample_method = DownsampleMethod::Random;
    o.resolution = 192;
    o.band_factor = 1.0;
    o.fill_cavities = true;
    return o;
  }
  if (name == "grid")
  {
    // The grid learner (docs/method.md): the same pull loss and SCC on trilinear SDF values at the nodes of a
    // grid of the cloud's spacing, warm-started from the cloud's occupancy; no network, no LibTorch in training.
    o.field = FieldType::Grid;
    o.use_adl = false;
    // The grid settings' own defaults (closing 1 spacing, blur 3 cells, target band 3 cells) were chosen on the three
    // simulated phantoms and checked on held-out sweeps and phantoms (docs/method.md, docs/benchmarks.md): the warm
    // start carries most of the accuracy; the closing bridges the sweeps' small gaps, the blur their tracking ripples
    // (less blur leaves the ripple, more shuts small holes such as the vertebra's foramen). The rate is in SDF units
    // per step (a larger one made crumbs).
    // Blur 2, not the field's 3: on sweeps whose poses are smoothed (the tools' default) the ripples are smaller, and 3
    // cells dissolved the scapula's thin blade (docs/benchmarks.md, "The grid's lattice").
    o.grid_init_blur = 2.0;
    // Closing 2 spacings, not the field's 1: where the majority vote thins the scapula's blade, 1 left holes in it;
    // 2 keeps it whole, at a small cost in volume and CD-L1 (docs/benchmarks.md, "Crumbs and the closing").
    o.grid_close = 2.0;
    // ... but closing 1 where it gives the warm start the same pieces and genus: closing 2 also fills the sweep's
    // ripple valleys and concavities (outward), and is needed only where 1 leaves a thin plate with pinholes or a
    // cloud's gaps open; the blur longer along the sweep, where tracking jitter moves whole frames
    // (docs/benchmarks.md, "The smaller closing where it keeps the topology").
    o.grid_close_min = 1.0;
    o.grid_sweep_blur = 1.25;
    // ... and blur 1 where both closings at blur 1 agree on a topology that blur 2 does not have: a thin arch that
    // blur 2 cuts (docs/benchmarks.md, "Thin arches and the blur").
    o.grid_blur_min = 1.0;
    // Pieces smaller than one voxel go: no piece of the object can be smaller than the data's own cell (a node the
    // pull loss turned inside at the edge of a thin blade; docs/benchmarks.md, "Crumbs and the closing").
    o.min_piece_volume = 1.0;
    o.iterations = 400;
    o.warmup_iterations = 0;
    o.learning_rate = 1e-4;
    o.knn_k = 10;
    o.queries_per_point = 10;
    o.uniform_queries = 0;
    o.downsample_method = DownsampleMethod::Random;
    o.resolution = 192;
    o.band_factor = 1.0;
    o.fill_cavities = true;
    return o;
  }
  if (name == "auto")
    return preset (defaultPreset (o.device));
  throw std::invalid_argument ("unknown preset '" + name +
                               "' (known: funsr, paper, neural_pull, scc_only, adl_only, fast, grid, auto)");
}

std::vector<std::string>
NeuralSdfOptions::presetNames ()
{
  return {"funsr", "paper", "neural_pull", "scc_only", "adl_only", "fast", "grid", "auto"};
}

std::string
NeuralSdfOptions::defaultPreset (const std::string &device)
{
  // The grid on a CPU: more accurate than fast on the test sweeps, with the truth's topology, and many times faster
  // (docs/benchmarks.md, "The smaller closing where it keeps the topology").
  return device.rfind ("cuda", 0) == 0 ? "funsr" : "grid";
}

std::string
NeuralSdfOptions::fallbackPreset (const std::string &device)
{
  return defaultPreset (device) == "grid" ? "fast" : "";
}

double
NeuralSdfOptions::sccWeight (double spacing) const
{
  return lambda_scc_spacing > 0 ? lambda_scc_spacing * spacing : lambda_scc;
}

void
NeuralSdfOptions::setHiddenLayers (int n)
{
  hidden_layers = n;
  if (skip_layer > hidden_layers)
    skip_layer = hidden_layers / 2 > 0 ? hidden_layers / 2 : -1;
}

void
NeuralSdfOptions::validate () const
{
  auto require = [] (bool ok, const char *what) {
    if (!ok)
      throw std::invalid_argument (std::string ("invalid setting: ") + what);
  };
  require (hidden_layers >= 1, "hidden_layers must be >= 1");
  require (hidden_width >= 4, "hidden_width must be >= 4");
  require (skip_layer <= hidden_layers, "skip_layer must be <= hidden_layers (or negative to disable)");
  require (skip_layer != 0, "skip_layer must not be 0");
  require (disc_hidden_layers >= 1 && disc_width >= 1, "discriminator needs at least one hidden layer");
  require (knn_k >= 1, "knn_k must be >= 1");
  require (sigma_scale > 0, "sigma_scale must be > 0");
  require (queries_per_point >= 1, "queries_per_point must be >= 1");
  require (uniform_queries >= 0, "uniform_queries must be >= 0");
  require (uniform_queries == 0 || inner_lattice >= 2 || outer_lattice >= 2, "lattices must have >= 2 points per axis");
  require (!fps_sizes.empty (), "fps_sizes must not be empty");
  for (int s : fps_sizes)
    require (s >= 1, "fps_sizes entries must be >= 1");
  require (lambda_scc >= 0 && lambda_adv >= 0, "loss weights must be >= 0");
  require (iterations >= 0, "iterations must be >= 0");
  require (batch_size >= 1, "batch_size must be >= 1");
  require (batch_residue_classes >= 1, "batch_residue_classes must be >= 1");
  require (learning_rate > 0 && disc_learning_rate > 0, "learning rates must be > 0");
  require (warmup_iterations >= 0, "warmup_iterations must be >= 0");
  require (plateau_window >= 0, "plateau_window must be >= 0 (0 = off)");
  require (plateau_tolerance >= 0, "plateau_tolerance must be >= 0");
  require (adam_beta1 >= 0 && adam_beta1 < 1 && adam_beta2 >= 0 && adam_beta2 < 1, "Adam betas must be in [0, 1)");
  require (threads >= 0, "threads must be >= 0");
  require (resolution >= 8 && resolution <= 2048, "resolution must be in [8, 2048]");
  require (padding >= 0, "padding must be >= 0");
  require (band_factor > 0, "band_factor must be > 0");
  require (grid_cell >= 0.25 && grid_cell <= 100, "grid_cell must be in [0.25, 100] point spacings");
  require (lambda_smooth >= 0, "lambda_smooth must be >= 0");
  require (grid_init_blur >= 0 && grid_init_blur <= 10, "grid_init_blur must be in [0, 10] cells");
  require (lambda_scc_spacing >= 0 && lambda_scc_spacing <= 1000, "lambda_scc_spacing must be in [0, 1000] point spacings");
  require (warm_start_steps >= 0, "warm_start_steps must be >= 0");
  require (warm_start_blur >= 0 && warm_start_blur <= 10, "warm_start_blur must be in [0, 10] cells");
  require (grid_sweep_blur >= 1 && grid_sweep_blur <= 10, "grid_sweep_blur must be in [1, 10] (times grid_init_blur)");
  require (std::isfinite (sweep_direction[0]) && std::isfinite (sweep_direction[1]) && std::isfinite (sweep_direction[2]),
           "sweep_direction must be finite");
  require (grid_close >= 0 && grid_close <= 50, "grid_close must be in [0, 50] point spacings");
  require (grid_blur_min <= 10, "grid_blur_min must be at most 10 cells (negative = off)");
  require (grid_close_min <= 50, "grid_close_min must be at most 50 point spacings (negative = off)");
  require (min_piece_volume >= 0 && min_piece_volume <= 1e9, "min_piece_volume must be in [0, 1e9] point-spacing cubes");
  require (grid_target_band >= 0, "grid_target_band must be >= 0 (0 = every boundary point is a target)");
  require (field != FieldType::Grid || !boundary_only, "the grid field finds its own boundary targets (no boundary_only)");
  require (field != FieldType::Grid || !use_adl, "the grid field has no adversarial constraint (use -no_adl)");
}

} // namespace pcl_neural_sdf
