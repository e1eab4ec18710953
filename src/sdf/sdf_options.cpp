#include <pcl_neural_sdf/sdf/sdf_options.h>

#include <cmath>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
void
require (bool ok, const char *what)
{
  if (!ok)
    throw std::invalid_argument (std::string ("invalid setting: ") + what);
}
} // namespace

void
SamplingOptions::validate () const
{
  require (knn_k >= 1, "knn_k must be >= 1");
  require (sigma_scale > 0, "sigma_scale must be > 0");
  require (queries_per_point >= 1, "queries_per_point must be >= 1");
  require (uniform_queries >= 0, "uniform_queries must be >= 0");
  require (uniform_queries == 0 || inner_lattice >= 2 || outer_lattice >= 2, "lattices must have >= 2 points per axis");
  require (!fps_sizes.empty (), "fps_sizes must not be empty");
  for (int s : fps_sizes)
    require (s >= 1, "fps_sizes entries must be >= 1");
}

double
LossOptions::sccWeight (double spacing) const
{
  return lambda_scc_spacing > 0 ? lambda_scc_spacing * spacing : lambda_scc;
}

void
LossOptions::validate () const
{
  require (lambda_scc >= 0 && lambda_adv >= 0, "loss weights must be >= 0");
  require (lambda_scc_spacing >= 0 && lambda_scc_spacing <= 1000, "lambda_scc_spacing must be in [0, 1000] point spacings");
}

void
NetworkOptions::setHiddenLayers (int n)
{
  hidden_layers = n;
  if (skip_layer > hidden_layers)
    skip_layer = hidden_layers / 2 > 0 ? hidden_layers / 2 : -1;
}

void
NetworkOptions::validate () const
{
  require (hidden_layers >= 1, "hidden_layers must be >= 1");
  require (hidden_width >= 4, "hidden_width must be >= 4");
  require (skip_layer <= hidden_layers, "skip_layer must be <= hidden_layers (or negative to disable)");
  require (skip_layer != 0, "skip_layer must not be 0");
  require (warm_start_steps >= 0, "warm_start_steps must be >= 0");
  require (warm_start_blur >= 0 && warm_start_blur <= 10, "warm_start_blur must be in [0, 10] cells");
}

void
DiscriminatorOptions::validate () const
{
  require (hidden_layers >= 1 && width >= 1, "discriminator needs at least one hidden layer");
  require (learning_rate > 0, "learning rates must be > 0");
}

void
GridOptions::validate () const
{
  require (cell >= 0.25 && cell <= 100, "grid_cell must be in [0.25, 100] point spacings");
  require (surface_iterations >= 0, "surface_iterations must be >= 0 (0 = the schedule's)");
  require (lambda_smooth >= 0, "lambda_smooth must be >= 0");
  require (init_blur >= 0 && init_blur <= 10, "grid_init_blur must be in [0, 10] cells");
  require (sweep_blur >= 1 && sweep_blur <= 10, "grid_sweep_blur must be in [1, 10] (times grid_init_blur)");
  require (std::isfinite (sweep_direction[0]) && std::isfinite (sweep_direction[1]) && std::isfinite (sweep_direction[2]),
           "sweep_direction must be finite");
  require (close >= 0 && close <= 50, "grid_close must be in [0, 50] point spacings");
  require (blur_min <= 10, "grid_blur_min must be at most 10 cells (negative = off)");
  require (close_min <= 50, "grid_close_min must be at most 50 point spacings (negative = off)");
  require (target_band >= 0, "grid_target_band must be >= 0 (0 = every boundary point is a target)");
  require (normal_neighbours >= 3 && normal_neighbours <= 200, "grid_normal_neighbours must be in [3, 200]");
}

void
ScheduleOptions::validate () const
{
  require (iterations >= 0, "iterations must be >= 0");
  require (batch_size >= 1, "batch_size must be >= 1");
  require (batch_residue_classes >= 1, "batch_residue_classes must be >= 1");
  require (learning_rate > 0, "learning rates must be > 0");
  require (warmup_iterations >= 0, "warmup_iterations must be >= 0");
  require (plateau_window >= 0, "plateau_window must be >= 0 (0 = off)");
  require (plateau_tolerance >= 0, "plateau_tolerance must be >= 0");
  require (adam_beta1 >= 0 && adam_beta1 < 1 && adam_beta2 >= 0 && adam_beta2 < 1, "Adam betas must be in [0, 1)");
}

void
MeshingOptions::validate () const
{
  require (resolution >= 8 && resolution <= 2048, "resolution must be in [8, 2048]");
  require (max_cell >= 0 && std::isfinite (max_cell), "max_cell must be a cell size >= 0 in input units (0 = off)");
  require (padding >= 0, "padding must be >= 0");
  require (band_factor > 0, "band_factor must be > 0");
  require (min_piece_volume >= 0 && min_piece_volume <= 1e9, "min_piece_volume must be in [0, 1e9] point-spacing cubes");
  require (trim_distance > 0 && trim_distance <= 1e6, "trim_distance must be in (0, 1e6] point spacings");
  require (project_confidence > 0 && project_confidence <= 100, "project_confidence must be in (0, 100]");
  require (project_max_radius >= 3 && project_max_radius <= 1e3, "project_max_radius must be in [3, 1000] point spacings");
}

void
SdfOptions::validate () const
{
  network.validate ();
  discriminator.validate ();
  sampling.validate ();
  losses.validate ();
  schedule.validate ();
  require (threads >= 0, "threads must be >= 0");
  meshing.validate ();
  grid.validate ();
  require (field != FieldType::Grid || !sampling.boundary_only, "the grid field finds its own boundary targets (no boundary_only)");
  require (field != FieldType::Grid || !losses.use_adl, "the grid field has no adversarial constraint (use -no_adl)");
}

} // namespace pcl_neural_sdf
