#pragma once

#include <pcl_neural_sdf/sdf/sdf_field.h>
#include <pcl_neural_sdf/sdf/sdf_options.h>

#include <functional>
#include <string>

namespace pcl_neural_sdf
{
/** What the progress callback sees. Losses are those of the current iteration. */
struct TrainingProgress
{
  int iteration = 0;          ///< 1-based: iterations done so far
  int iterations = 0;         ///< planned total (shrinks when convergence detection ends training sooner)
  double loss_total = 0;      ///< the generator objective: pull + λ_scc·SCC + λ_adv·adversarial
  double loss_pull = 0;
  double loss_scc = 0;        ///< 0 when SCC is off
  double loss_adv = 0;        ///< generator's adversarial term; 0 when ADL is off
  double loss_disc = 0;       ///< discriminator loss; 0 when ADL is off
  double learning_rate = 0;
  double elapsed_s = 0;
  double eta_s = 0;
};

/** Return false to stop training; the field keeps the state reached so far. */
using ProgressCallback = std::function<bool (const TrainingProgress &)>;

struct TrainingReport
{
  std::size_t input_points = 0;      ///< points given
  std::size_t training_points = 0;   ///< after downsampling
  std::size_t num_queries = 0;
  std::size_t num_uniform_queries = 0;
  std::size_t boundary_points = 0;   ///< training points the discriminator judges (adversarial samples "boundary")
  double point_spacing = 0;          ///< the training points' median nearest-neighbour distance (normalised units)
  double lambda_scc = 0;             ///< SCC's weight used (options.losses.sccWeight (point_spacing)); 0 when SCC is off
  int iterations_run = 0;
  bool stopped_early = false;        ///< stopped by the progress callback
  int converged_at = 0;              ///< iteration at which convergence detection began the final decay; 0 = never
  TrainingProgress last;             ///< losses of the last iteration run
  double sampling_s = 0;
  double training_s = 0;
  int warm_start_steps = 0;          ///< occupancy-fitting steps run before the pull loss (options.network.warm_start_steps)
  double warm_start_s = 0;           ///< their time (part of training_s)
  double warm_start_loss = 0;        ///< their last mean |s - occupancy distance| (normalised units)
  std::string warm_start_skipped;    ///< why a requested warm start did not run (its grid could not be built), or ""
  double grid_close_used = -1;       ///< the grid field's closing, point spacings (grid_close or grid_close_min); -1 = none
  std::string grid_close_choice;     ///< why that closing (grid_close_min on): both starts' pieces and genus, or ""
  double grid_blur_used = -1;        ///< the grid field's warm-start blur, cells (grid_init_blur or grid_blur_min); -1 = none
  std::string cloud_kind;            ///< the grid field's reading of the cloud: "volumetric", "surface" or "oriented" (its normals; "" = no grid)
  double shell_radius = 0;           ///< surface: the shell's radius around the points, point spacings
  double noise_spacings = -1;        ///< a scan without normals: its points' spread along their normals, point spacings (-1 = not measured)
  double level_shift = 0;            ///< surface read as a solid: its zero level moved inward by this, point spacings
  bool normals_estimated = false;    ///< oriented: the normals were estimated from the points (none were given)

  /** The grid read the cloud as points on a surface (a scan), not as voxels of a solid: its mesh is projected onto
    * the points (MeshingOptions::project) and it trains at most GridOptions::surface_iterations steps. */
  bool surfacePoints () const { return cloud_kind == "surface" || cloud_kind == "oriented"; }
};

/** Thrown (by the grid field's trainer) when the cloud encloses no volume at the grid's spacing: the warm start has
  * no inside. A network preset learns such a cloud (NeuralImplicitSurface's fallback options). */
class EnclosesNoVolume : public std::invalid_argument
{
public:
  using std::invalid_argument::invalid_argument;
};

/** Learns an SdfField from a point cloud: checks and normalises the cloud, then trains the kind of field
  * options.field names — the grid (the pull loss and SCC on SDF values at grid nodes, from the occupancy's warm
  * start) or the network (the pull loss, SCC and OSC-ADL on an MLP, LibTorch on any device). LibTorch stays inside
  * the implementation. */
class SdfTrainer
{
public:
  explicit SdfTrainer (const SdfOptions &options = SdfOptions ()) : options_ (options) {}

  void setOptions (const SdfOptions &options) { options_ = options; }
  const SdfOptions &getOptions () const { return options_; }
  /** Called every `interval` iterations and after the last one. */
  void setProgressCallback (ProgressCallback cb, int interval = 10)
  {
    callback_ = std::move (cb);
    callback_interval_ = std::max (1, interval);
  }

  /** Points in the input frame. Throws std::invalid_argument on bad input (empty, non-finite, too few points)
    * and std::runtime_error on a bad device. */
  SdfField train (const PointMatrix &points, TrainingReport *report = nullptr) const;

  /** With a normal per point (input frame, pointing out of the object, any non-zero length): the grid field's warm
    * start takes its sign from them (the tangent plane of the nearest point), so an open scan trains as a closed
    * one does; GridOptions::cloud_kind Volumetric ignores them, and so does a network. Throws
    * std::invalid_argument when their count differs from the points' or one is zero or not finite. */
  SdfField train (const PointMatrix &points, const PointMatrix &normals, TrainingReport *report) const;

  /** Continues training an existing field (same normalisation) for options.schedule.iterations more steps. */
  SdfField train (const PointMatrix &points, const SdfField &start, TrainingReport *report) const;

  /** As above, the points handed over: freed once normalised, so a large cloud is held once while the field learns
    * (7.7 M points: 93 MB less). */
  SdfField train (PointMatrix &&points, TrainingReport *report = nullptr) const;
  SdfField train (PointMatrix &&points, const PointMatrix &normals, TrainingReport *report) const;

private:
  /** `release`: the points' own matrix, emptied once they are normalised (the rvalue overloads). */
  SdfField trainWith (const PointMatrix &points, const PointMatrix *normals, const SdfField &start, TrainingReport *report,
                      PointMatrix *release = nullptr) const;
  SdfOptions options_;
  ProgressCallback callback_;
  int callback_interval_ = 10;
};

} // namespace pcl_neural_sdf
