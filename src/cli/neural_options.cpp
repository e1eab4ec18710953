#include "cli/neural_options.h"
#include "cli/option_table.h"

#include <algorithm>
#include <cstdio>
#include <thread>
#include <unistd.h>

namespace pcl_neural_sdf
{
namespace cli
{
namespace
{
/** Every learner and mesher setting, one table per concern (SdfOptions's parts): flag, member, help, range, JSON key.
  * Preset-dependent settings are left unset in the Slicer description (P): Slicer then passes nothing and the preset
  * decides. */
constexpr bool P = true;

OptionTable<GridOptions>
gridTable ()
{
  using O = GridOptions;
  OptionTable<O> t;
  t.number ("-grid_cell", &O::cell, "grid field: node spacing, in point spacings", 0.25, 100, "grid_cell", P)
      .number ("-lambda_smooth", &O::lambda_smooth, "grid field: weight of the smoothness term (cell * Laplacian)^2", 0, 1e6, "lambda_smooth", P)
      .number ("-grid_blur", &O::init_blur, "grid field: Gaussian blur of the warm start, cells (0 = off)", 0, 10, "grid_init_blur", P)
      .flag ("-grid_blur_occupancy", &O::blur_occupancy, true, "grid field: blur the warm start's occupancy, not its signed distance (thin parts thin less, convex ones shrink more)", "grid_blur_occupancy")
      .number ("-grid_sweep_blur", &O::sweep_blur, "grid field: the warm start's blur along a sequence's sweep (its frames' common normal), times -grid_blur (1 = the same as across)", 1, 10, "grid_sweep_blur", P)
      .number ("-grid_close", &O::close, "grid field: closing radius of the warm start's occupancy, point spacings (0 = off)", 0, 50, "grid_close", P)
      .number ("-grid_close_min", &O::close_min, "grid field: a smaller closing, used when its warm start has the same pieces and genus as -grid_close's (negative = off)", -1, 50, "grid_close_min", P)
      .number ("-grid_blur_min", &O::blur_min, "grid field: a smaller warm-start blur, cells, used when at it both closings agree on pieces and genus that differ from the chosen start's (a thin arch the larger blur cut; negative = off)", -1, 10, "grid_blur_min", P)
      .choice ("-cloud_kind", &O::cloud_kind, "grid field: the cloud is auto (decided from the data) | volumetric (points filling a solid: voxels) | surface (points on a closed surface: a scan) | oriented (points with normals)",
               {{"auto", CloudKind::Automatic}, {"volumetric", CloudKind::Volumetric}, {"surface", CloudKind::Surface},
                {"oriented", CloudKind::Oriented}}, "cloud_kind", P)
      .number ("-surface_iterations", &O::surface_iterations, "grid field: at most this many pull steps on a cloud read as surface points, whose mesh is then projected onto them (0 = -iterations)", 0, 1e9, "surface_iterations", P)
      .number ("-grid_normal_k", &O::normal_neighbours, "grid field: neighbours per point of the normals estimated for a cloud without them, where it is read as an open scan", 3, 200, "grid_normal_neighbours", P)
      .number ("-grid_band", &O::target_band, "grid field: boundary points within this many cells of the warm start's surface are targets (0 = all)", 0, 1e6, "grid_target_band", P);
  return t;
}

OptionTable<NetworkOptions>
networkTable ()
{
  using O = NetworkOptions;
  OptionTable<O> t;
  t.number<int> ("-hidden_layers", &O::hidden_layers, "SDF network hidden layers", 1, 64, "hidden_layers", P,
                 [] (O &o, int n) { o.setHiddenLayers (n); })
      .number ("-hidden_width", &O::hidden_width, "SDF network width", 1, 4096, "hidden_width", P)
      .number ("-skip_layer", &O::skip_layer, "layer taking the input again (negative: none; middle if -hidden_layers is below it)", -1, 64, "skip_layer", P)
      .number ("-warm_start", &O::warm_start_steps, "network: steps fitting it to the occupancy's signed distance before the pull loss (0 = off)", 0, 1e9, "warm_start_steps", P)
      .number ("-warm_start_blur", &O::warm_start_blur, "network: Gaussian blur of that signed distance, cells", 0, 10, "warm_start_blur", P);
  return t;
}

OptionTable<DiscriminatorOptions>
discriminatorTable ()
{
  using O = DiscriminatorOptions;
  OptionTable<O> t;
  t.number ("-disc_width", &O::width, "discriminator width", 1, 4096, "disc_width", P)
      .number ("-disc_layers", &O::hidden_layers, "discriminator hidden layers", 0, 64, "disc_hidden_layers", P)
      .choice ("-disc_init", &O::init, "reference (the reference code's; saturated, see docs/method.md) | default (LibTorch's)",
               {{"reference", DiscriminatorInit::Reference}, {"default", DiscriminatorInit::Default}}, "disc_init", P)
      .number ("-disc_lr", &O::learning_rate, "discriminator learning rate", 0, 1, "disc_learning_rate", P);
  return t;
}

OptionTable<LossOptions>
lossTable ()
{
  using O = LossOptions;
  OptionTable<O> t;
  t.number ("-lambda_scc", &O::lambda_scc, "weight of the sign consistency constraint", 0, 1000, "lambda_scc", P)
      .number ("-lambda_scc_spacing", &O::lambda_scc_spacing, "SCC's weight in point spacings, replacing -lambda_scc (0 = off): the same outward push on any object size (docs/method.md)", 0, 1000, "lambda_scc_spacing", P)
      .number ("-lambda_adv", &O::lambda_adv, "weight of the adversarial on-surface constraint", 0, 1000, "lambda_adv", P)
      .flag ("-no_scc", &O::use_scc, false, "disable the sign consistency constraint", "use_scc")
      .flag ("-no_adl", &O::use_adl, false, "disable the adversarial on-surface constraint", "use_adl")
      .flag ("-adl", &O::use_adl, true, "enable the adversarial on-surface constraint")
      .choice ("-adl_samples", &O::adversarial_samples, "queries (reference: s at every query) | projected (s at the pulled queries) | boundary (s at the cloud's boundary points)",
               {{"queries", AdversarialSamples::Queries}, {"projected", AdversarialSamples::Projected},
                {"boundary", AdversarialSamples::Boundary}}, "adl_samples", P)
      .choice ("-adl_loss", &O::adversarial_loss, "lsgan (reference: sigmoid discriminator, least squares) | hinge (spectrally normalised critic, hinge loss)",
               {{"lsgan", AdversarialLoss::LeastSquares}, {"hinge", AdversarialLoss::Hinge}}, "adl_loss", P)
      .flag ("-squared_pull", &O::squared_pull, true, "squared pull loss (paper Eq. 4) instead of the distance", "squared_pull")
      .reported ("half_adversarial", &O::half_adversarial);
  return t;
}

OptionTable<SamplingOptions>
samplingTable ()
{
  using O = SamplingOptions;
  OptionTable<O> t;
  t.flag ("-boundary_only", &O::boundary_only, true, "network: train on the cloud's boundary points only (a solid's outer layer), not its interior", "boundary_only")
      .number ("-knn", &O::knn_k, "sigma = distance to the k-th neighbour", 1, 10000, "knn_k", P)
      .number ("-sigma_scale", &O::sigma_scale, "queries ~ p + sigma_scale*sigma*N(0,I)", 0, 100, "sigma_scale", P)
      .number ("-queries_per_point", &O::queries_per_point, "queries drawn around each point", 1, 10000, "queries_per_point", P)
      .number ("-uniform_queries", &O::uniform_queries, "queries drawn from the uniform lattices", 0, 1e8, "uniform_queries", P)
      .number ("-downsample_limit", &O::downsample_limit, "clouds larger than this are downsampled", 1, 1e9, "downsample_limit", P)
      .choice ("-downsample", &O::downsample_method, "fps (farthest point, 5000+15000) | random",
               {{"fps", DownsampleMethod::FarthestPoint}, {"random", DownsampleMethod::Random}}, "downsample", P);
  return t;
}

OptionTable<ScheduleOptions>
scheduleTable ()
{
  using O = ScheduleOptions;
  OptionTable<O> t;
  t.number ("-iterations", &O::iterations, "training iterations", 1, 1e9, "iterations", P)
      .number ("-batch", &O::batch_size, "queries per iteration", 1, 1e7, "batch_size", P)
      .number ("-lr", &O::learning_rate, "SDF learning rate (warm-up, then cosine to 0)", 1e-9, 1, "learning_rate", P)
      .number ("-warmup", &O::warmup_iterations, "warm-up iterations", 0, 1e9, "warmup_iterations", P)
      .number ("-plateau", &O::plateau_window, "convergence detection window, steps (0 = off; then a final decay over one window)", 0, 1e9, "plateau_window", P)
      .number ("-plateau_tol", &O::plateau_tolerance, "relative pull-loss improvement per window below which training ends", 0, 1, "plateau_tolerance", P);
  return t;
}

OptionTable<MeshingOptions>
meshingTable ()
{
  using O = MeshingOptions;
  OptionTable<O> t;
  t.number ("-resolution", &O::resolution, "marching-cubes cells along the padded box's largest side", 8, 2048, "resolution", P)
      .number ("-mesh_max_cell", &O::max_cell, "marching-cubes cells no larger than this, mm: the resolution raised up to 2048 where needed (0 = off; the voxel size, e.g. 0.5, meshes a large bone at its data's resolution)", 0, 1e6, "max_cell", P)
      .number ("-padding", &O::padding, "box padding per side, fraction of the largest extent", 0, 1, "padding", P)
      .number ("-iso", &O::iso_level, "iso-level of the surface, input units (mm)", -1e6, 1e6, "iso_level", P)
      .number ("-band", &O::band_factor, "coarse-to-fine band, in cell diagonals", 0.01, 100, "band_factor", P)
      .flag ("-keep_cavities", &O::fill_cavities, false, "mesh the field's cavities too (inner shells where f > iso does not reach the box border)", "fill_cavities")
      .flag ("-fill_cavities", &O::fill_cavities, true, "turn the field's cavities inside before meshing (the grid's and small_network's setting)")
      .number ("-min_piece", &O::min_piece_volume, "remove mesh pieces enclosing less than this many cubes of the point spacing (0 = keep all)", 0, 1e9, "min_piece_volume", P)
      .choice ("-trim", &O::trim, "cut the mesh back to the data: auto (where over a tenth of the faces lie beyond -trim_distance: an open scan) | on | off",
               {{"auto", TrimMode::Automatic}, {"on", TrimMode::On}, {"off", TrimMode::Off}}, "trim", P)
      .number ("-trim_distance", &O::trim_distance, "faces farther than this many point spacings from every input point are trimmed", 1e-3, 1e6, "trim_distance", P)
      .choice ("-project", &O::project, "move the mesh's vertices onto the points' surface (a local quadratic fit): auto (a cloud read as surface points, not ultrasound voxels) | on | off",
               {{"auto", ProjectionMode::Automatic}, {"on", ProjectionMode::On}, {"off", ProjectionMode::Off}}, "project", P)
      .number ("-project_confidence", &O::project_confidence, "the projection's confidence-interval width, standard deviations: larger averages over more points (smoother, rounder)", 1e-3, 100, "project_confidence", P)
      .number ("-project_max_radius", &O::project_max_radius, "the projection's largest neighbourhood, point spacings", 3, 1e3, "project_max_radius", P);
  return t;
}

const OptionTable<SdfOptions> &
neuralTable ()
{
  using O = SdfOptions;
  static const OptionTable<O> t = [] {
    OptionTable<O> t;
    t.choice ("-field", &O::field, "mlp (a network, the paper) | grid (SDF values on a grid, seconds on a CPU; docs/method.md)",
              {{"mlp", FieldType::Mlp}, {"grid", FieldType::Grid}}, "field", P)
        .nested (&O::schedule, scheduleTable ())
        .nested (&O::grid, gridTable ())
        .nested (&O::network, networkTable ())
        .nested (&O::discriminator, discriminatorTable ())
        .nested (&O::losses, lossTable ())
        .nested (&O::sampling, samplingTable ())
        .nested (&O::meshing, meshingTable ())
        .number ("-seed", &O::seed, "random seed (same seed => same mesh on CPU)", 0, 9e15, "seed")
        .text ("-device", &O::device, "cpu | cuda | cuda:N", "device")
        .number ("-threads", &O::threads, "threads (0 = all cores)", 0, 1024, "threads");
    return t;
  }();
  return t;
}
/** Options only a network uses: given with -preset auto on a CPU they ask for one (auto's fallback, SdfPresets), not
  * the grid. */
const std::vector<std::string> &
networkOnlyFlags ()
{
  static const std::vector<std::string> flags{"-hidden_layers", "-hidden_width", "-skip_layer", "-disc_lr", "-disc_width",
                                              "-disc_layers", "-disc_init", "-adl_samples", "-adl_loss", "-adl",
                                              "-lambda_adv", "-warm_start", "-warm_start_blur", "-boundary_only"};
  return flags;
}

} // namespace

std::vector<OptionDoc>
neuralOptionDocs ()
{
  // The defaults shown are those a plain run gets on a CPU: auto's (the grid), and for a network's options those of
  // auto's fallback, which they select.
  const std::string net_preset = SdfPresets::fallback ("auto");
  std::string help = "applied first, flags below override; [defaults] below are auto's on a CPU (grid), a network's "
                     "options " + net_preset + "'s:";
  for (const auto &e : SdfPresets::entries ())
    help += " " + e.name + " = " + e.summary + ";";
  help.pop_back ();
  std::vector<OptionDoc> d{choiceOption ("-preset", "auto", help, SdfPresets::names ())};
  const auto net = neuralTable ().docs (SdfPresets::get (net_preset));
  const auto &only = networkOnlyFlags ();
  for (auto &o : neuralTable ().docs (SdfPresets::get ("auto")))
  {
    if (std::find (only.begin (), only.end (), o.name) != only.end ())
      for (const auto &n : net)
        if (n.name == o.name)
          o = n;
    d.push_back (std::move (o));
  }
  return d;
}

/** A preset, then every flag of the table over it; checked. */
static SdfOptions
presetWithFlags (const CommandLine &args, const std::string &preset)
{
  SdfOptions o;
  try
  {
    o = SdfPresets::get (preset);
  }
  catch (const std::invalid_argument &e)
  {
    throw ToolError (e.what ());
  }
  if (args.has ("-adl") && args.has ("-no_adl"))
    throw ToolError ("options -adl and -no_adl contradict each other");
  neuralTable ().parse (args, o);
  const unsigned cores = std::max (1u, std::thread::hardware_concurrency ());
  if (o.threads > int (4 * cores))
    throw ToolError ("option -threads: " + std::to_string (o.threads) + " is more than 4 x the " + std::to_string (cores) +
                     " cores (0 = all cores)");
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

SdfOptions
parseNeuralOptions (const CommandLine &args, const std::string &default_preset, std::string *resolved_preset,
                    std::optional<SdfOptions> *fallback)
{
  std::string preset = default_preset, device = SdfOptions ().device;
  args.get ("-preset", preset);
  args.get ("-device", device);
  if (fallback)
    fallback->reset ();
  if (preset == "auto")
  {
    preset = SdfPresets::resolve ("auto", device);
    const std::string net = SdfPresets::fallback ("auto", device);
    if (!net.empty ())
    {
      std::string field;
      args.get ("-field", field);
      bool network = field == "mlp";
      for (const auto &f : networkOnlyFlags ())
        network = network || args.has (f);
      if (network)
        preset = net;  // a network's option given: the network preset, not the grid
      else if (fallback)
        *fallback = presetWithFlags (args, net);  // the same flags on the network, for a cloud without an inside
    }
  }
  if (resolved_preset)
    *resolved_preset = preset;
  return presetWithFlags (args, preset);
}

Json
settingsJson (const SdfOptions &o, const std::string &preset)
{
  Json j;
  j.set ("preset", preset);
  neuralTable ().addJson (j, o);
  return j;
}

template <typename PointT>
Json
usedSettingsJson (const pcl::NeuralImplicitSurface<PointT> &nis, const std::string &preset)
{
  const SdfOptions &used = nis.getOptionsUsed ();
  return settingsJson (used, nis.getFallbackReason ().empty () ? preset : SdfPresets::fallback ("auto", used.device));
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

template <typename PointT>
MeshTopology
reportReconstruction (const pcl::NeuralImplicitSurface<PointT> &nis, const pcl::PolygonMesh &mesh,
                      bool sweep_blur_given)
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
    if (nis.getLambdaSignConsistencySpacing () > 0 && tr.lambda_scc > 0)
      std::fprintf (stderr, "  SCC weight: %.4g (%g point spacings of %.4g mm)\n", tr.lambda_scc,
                    nis.getLambdaSignConsistencySpacing (), tr.point_spacing * nis.getField ().normalisation ().scale);
    if (tr.warm_start_steps)
      std::fprintf (stderr, "  warm start: %.3f s of it (%d steps fitting the occupancy's distance, last |error| %.2g)\n",
                    tr.warm_start_s, tr.warm_start_steps, tr.warm_start_loss);
    if (!tr.warm_start_skipped.empty ())
      std::fprintf (stderr, "  warning: warm start skipped: %s\n", tr.warm_start_skipped.c_str ());
    if (tr.cloud_kind == "oriented")
      std::fprintf (stderr, "  grid warm start: the points' tangent planes, by %s\n",
                    tr.normals_estimated ? "normals estimated from the points" : "the cloud's normals");
    if (tr.noise_spacings >= 0)
      std::fprintf (stderr, "  the points' spread along their estimated normals: %.2f point spacings\n", tr.noise_spacings);
    if (tr.cloud_kind == "surface" && tr.shell_radius > 0)
      std::fprintf (stderr, "  grid warm start: a surface cloud (the mid-surface of a shell of %g point spacings around the points)\n",
                    tr.shell_radius);
    if (tr.cloud_kind == "surface" && tr.shell_radius == 0)
      std::fprintf (stderr, "  grid warm start: a surface cloud closed into a solid (no cavity at the closing), its zero level "
                            "moved %.2g point spacings inward to the points' median\n", tr.level_shift);
    if (!tr.grid_close_choice.empty ())
      std::fprintf (stderr, "  grid closing: %g point spacings, blur %g cells (%s)\n", tr.grid_close_used, tr.grid_blur_used,
                    tr.grid_close_choice.c_str ());
    const auto &o = nis.getOptions ();
    if (sweep_blur_given && o.field == pcl_neural_sdf::FieldType::Grid && o.grid.sweep_blur > 1 &&
        o.grid.sweep_direction == std::array<double, 3>{{0, 0, 0}})
      std::fprintf (stderr, "  warning: -grid_sweep_blur did nothing: the input has no sweep direction (a point cloud, "
                            "or a sequence whose frames are not near parallel)\n");
  }
  if (!nis.getFallbackReason ().empty ())
    std::fprintf (stderr, "  note: preset auto trained %s instead of the grid field: %s\n",
                  SdfPresets::fallback ("auto", nis.getOptionsUsed ().device).c_str (), nis.getFallbackReason ().c_str ());
  const auto &trim = nis.getTrimReport ();
  if (trim.faces_removed)
    std::fprintf (stderr, "  trimmed to the data: %zu of %zu faces removed, farther than %.4g from every point (%zu more at "
                          "vertices the cut left non-manifold; an open scan: the mesh is open; -trim off keeps it closed)\n",
                  trim.faces_removed - trim.non_manifold_faces_removed, trim.faces_removed + trim.faces_kept,
                  trim.max_distance, trim.non_manifold_faces_removed);
  const auto &pr = nis.getProjectionReport ();
  if (pr.vertices_moved)
    std::fprintf (stderr, "  projected onto the points: %zu vertices moved (mean %.3g, max %.3g), %zu kept (too few points or at the "
                          "data's edge); noise %.3g, spacing %.3g (-project off keeps the field's mesh)\n",
                  pr.vertices_moved, pr.mean_move, pr.max_move, pr.vertices_kept, pr.noise, pr.spacing);
  std::string extra;
  if (mr.cavities_filled)
    extra += ", " + std::to_string (mr.cavities_filled) + (mr.cavities_filled == 1 ? " cavity" : " cavities") + " filled";
  if (mr.pieces_removed)
    extra += ", " + std::to_string (mr.pieces_removed) + (mr.pieces_removed == 1 ? " piece" : " pieces") + " under -min_piece removed (" +
             std::to_string (mr.piece_faces_removed) + " faces)";
  std::fprintf (stderr, "  meshing:  %.3f s (grid %dx%dx%d, %zu field evaluations, marching cubes %.3f s%s)\n",
                nis.getMeshingSeconds (), mr.dims[0], mr.dims[1], mr.dims[2], mr.evaluations, mr.marching_s, extra.c_str ());
  return reportMesh (mesh);
}

template <typename PointT>
void
addReconstructionJson (Json &j, const pcl::NeuralImplicitSurface<PointT> &nis, const MeshTopology &topo,
                       const PhaseTimer &timer)
{
  const auto &tr = nis.getTrainingReport ();
  const auto &mr = nis.getMeshingReport ();
  Json timings, losses, counts;
  timings.set ("sampling_s", tr.sampling_s).set ("training_s", tr.training_s).set ("meshing_s", nis.getMeshingSeconds ());
  if (tr.warm_start_steps)
    timings.set ("warm_start_s", tr.warm_start_s);
  // The tool's own phases (loading, reconstruction, saving) as measured around the calls.
  for (const auto &kv : timer.phases ())
    timings.set (kv.first, kv.second);
  losses.set ("total", tr.last.loss_total)
      .set ("pull", tr.last.loss_pull)
      .set ("scc", tr.last.loss_scc)
      .set ("scc_weight", tr.lambda_scc)
      .set ("adversarial", tr.last.loss_adv)
      .set ("discriminator", tr.last.loss_disc);
  counts.set ("input_points", tr.input_points)
      .set ("training_points", tr.training_points)
      .set ("queries", tr.num_queries)
      .set ("boundary_points", tr.boundary_points)
      .set ("warm_start_steps", tr.warm_start_steps)
      .set ("iterations_run", tr.iterations_run)
      .set ("stopped_early", tr.stopped_early)
      .set ("converged_at", tr.converged_at)
      .set ("field_evaluations", mr.evaluations)
      .set ("cavities_filled", mr.cavities_filled)
      .set ("pieces_removed", mr.pieces_removed)
      .set ("faces_trimmed", nis.getTrimReport ().faces_removed)
      .set ("vertices_projected", nis.getProjectionReport ().vertices_moved);
  if (nis.getProjectionReport ().vertices_moved)
    counts.set ("projection_noise", nis.getProjectionReport ().noise)
        .set ("projection_mean_move", nis.getProjectionReport ().mean_move)
        .set ("projection_max_move", nis.getProjectionReport ().max_move);
  if (tr.grid_close_used >= 0)
    counts.set ("grid_close_used", tr.grid_close_used);
  if (tr.grid_blur_used >= 0)
    counts.set ("grid_blur_used", tr.grid_blur_used);
  if (!tr.cloud_kind.empty ())
    counts.set ("cloud_kind", tr.cloud_kind);
  if (tr.cloud_kind == "oriented")
    counts.set ("normals", tr.normals_estimated ? "estimated" : "given");
  if (tr.shell_radius > 0)
    counts.set ("shell_radius", tr.shell_radius);
  if (tr.cloud_kind == "surface" && tr.shell_radius == 0)
    counts.set ("level_shift", tr.level_shift);
  if (tr.noise_spacings >= 0)
    counts.set ("noise_spacings", tr.noise_spacings);
  addTopologyJson (counts, topo);
  if (!nis.getFallbackReason ().empty ())
    j.set ("fallback_reason", nis.getFallbackReason ());
  j.set ("timings", timings).set ("final_losses", losses).set ("counts", counts);
}

#define PNS_INSTANTIATE_REPORTS(T)                                                                                 \
  template Json usedSettingsJson<T> (const pcl::NeuralImplicitSurface<T> &, const std::string &);                  \
  template MeshTopology reportReconstruction<T> (const pcl::NeuralImplicitSurface<T> &, const pcl::PolygonMesh &,   \
                                                 bool);                                                             \
  template void addReconstructionJson<T> (Json &, const pcl::NeuralImplicitSurface<T> &, const MeshTopology &,     \
                                          const PhaseTimer &);
PNS_INSTANTIATE_REPORTS (pcl::PointXYZ)
PNS_INSTANTIATE_REPORTS (pcl::PointNormal)
#undef PNS_INSTANTIATE_REPORTS

} // namespace cli
} // namespace pcl_neural_sdf
