#include <pcl_neural_sdf/sdf/neural_sdf_trainer.h>
#include <pcl_neural_sdf/sdf/query_sampling.h>

#include "sdf/grid_pull.h"
#include "sdf/grid_sdf.h"
#include "sdf/losses.h"
#include "sdf/training_schedule.h"
#include "sdf/neural_sdf_field_impl.h"

#include <chrono>
#include <cmath>
#include <random>

namespace pcl_neural_sdf
{
namespace
{
using Clock = std::chrono::steady_clock;

double
secondsSince (Clock::time_point t0)
{
  return std::chrono::duration<double> (Clock::now () - t0).count ();
}

torch::Tensor
toTensor (const PointMatrix &m, const torch::Device &device)
{
  return torch::from_blob (const_cast<float *> (m.data ()), {m.rows (), 3}, torch::kFloat32).clone ().to (device);
}
} // namespace

NeuralSdfField
NeuralSdfTrainer::train (const PointMatrix &points, TrainingReport *report) const
{
  return train (points, NeuralSdfField (), report);
}

NeuralSdfField
NeuralSdfTrainer::train (const PointMatrix &points, const NeuralSdfField &start, TrainingReport *report) const
{
  const NeuralSdfOptions &o = options_;
  o.validate ();
  TrainingReport local;
  TrainingReport &rep = report ? *report : local;
  rep = TrainingReport ();
  rep.input_points = points.rows ();

  // Validate and normalise before any LibTorch work, so bad input fails fast.
  const UnitBoxNormalisation norm = start.empty () ? UnitBoxNormalisation::fromPoints (points) : start.normalisation ();
  if (points.rows () <= o.knn_k)
    throw std::invalid_argument ("the point cloud has " + std::to_string (points.rows ()) +
                                 " points; at least knn_k + 1 = " + std::to_string (o.knn_k + 1) + " are needed");
  const torch::Device device = detail::parseDevice (o.device);
  detail::configureThreads (o.threads);
  if (o.field == FieldType::Grid)
  {
    if (!start.empty ())
      throw std::invalid_argument ("a grid field trains from its own warm start; continuing a saved field needs a network");
    const detail::SdfGrid grid = detail::GridPull (o).train (norm.toNormalised (points), rep, callback_, callback_interval_);
    auto model = std::make_shared<detail::GridSdf> (grid.dims, grid.origin, grid.cell);
    model->setValues (grid.values);
    model->to (device);
    model->eval ();
    auto impl = std::make_shared<NeuralSdfField::Impl> ();
    impl->norm = norm;
    impl->device = device;
    impl->model = model;
    return NeuralSdfField (impl);
  }
  torch::manual_seed (o.seed);

  const auto t_sampling = Clock::now ();
  const QuerySamples samples = QuerySampler (o).sample (norm.toNormalised (points), o.seed);
  rep.training_points = samples.centres.rows ();
  rep.num_queries = samples.queries.rows ();
  rep.num_uniform_queries = samples.num_uniform;
  const torch::Tensor queries = toTensor (samples.queries, device);
  const torch::Tensor targets = toTensor (samples.targets, device);
  rep.sampling_s = secondsSince (t_sampling);

  auto impl = std::make_shared<NeuralSdfField::Impl> ();
  impl->norm = norm;
  impl->device = device;
  if (start.empty ())
    impl->model = detail::makeSdfModel (o);
  else
  {
    // Continue from a copy so the caller's field is left as it was.
    impl->model = detail::makeSdfModel (start.architecture ());
    torch::NoGradGuard ng;
    auto dst = impl->model->named_parameters ();
    for (const auto &p : start.impl ()->model->named_parameters ())
      dst[p.key ()].copy_ (p.value ().to (torch::kCPU));
  }
  impl->model->to (device);
  impl->model->train ();

  const bool hinge = o.adversarial_loss == AdversarialLoss::Hinge;
  const double critic_scale = std::max (1e-12, double (samples.sigma.mean ()) * o.sigma_scale);
  detail::Discriminator disc (o.disc_hidden_layers, o.disc_width, o.disc_leaky_slope, o.disc_init, hinge);
  disc.to (device);
  torch::optim::Adam opt_sdf (impl->model->parameters (),
                              torch::optim::AdamOptions (o.learning_rate).betas ({o.adam_beta1, o.adam_beta2}));
  torch::optim::Adam opt_disc (disc.parameters (),
                               torch::optim::AdamOptions (o.disc_learning_rate).betas ({o.adam_beta1, o.adam_beta2}));
  const torch::Tensor real_input = torch::zeros ({1, 1}, torch::TensorOptions ().device (device));

  detail::BatchSelector batches (samples.queries.rows (), o, o.seed + 1);
  // The boundary points the discriminator judges, and a batch of them per step (as many as the queries, at most all).
  torch::Tensor boundary;
  std::mt19937_64 boundary_rng (o.seed + 2);
  std::vector<std::int64_t> boundary_idx;
  if (o.use_adl && o.adversarial_samples == AdversarialSamples::Boundary)
  {
    // Found in the whole cloud, not the downsampled centres: sparse centres' neighbourhoods reach deep inside, so
    // interior points would be judged "on the surface". 26 neighbours = a voxel lattice's 3×3×3 cube, so on a
    // voxelised cloud exactly the outer layer is found. A voxel centre lies half a voxel inside the mask's boundary:
    // the judged point is moved there, half the point spacing outward. Points facing a gap of two spacings or less
    // (a cavity the pull loss closes: a lost frame or dropout inside a solid) are not judged: s = 0 there blew inner
    // bubbles (measured on the vertebra). The probe 2 spacings outward finds the far wall within 1.5 (not 1: a
    // lattice's k-NN ties tilt the outward direction by up to 20°).
    const PointMatrix normalised = norm.toNormalised (points);
    const CloudBoundary cb = boundaryPoints (normalised, std::min<int> (26, int (normalised.rows ()) - 1), o.threads);
    PointMatrix probes (cb.index.size (), 3);
    for (std::size_t i = 0; i < cb.index.size (); ++i)
      probes.row (i) = normalised.row (cb.index[i]) + 2.f * cb.spacing * cb.outward.row (i);
    const std::vector<int> across = nearestNeighbours (normalised, probes, o.threads);
    std::vector<Eigen::Index> judged_rows;
    for (std::size_t i = 0; i < cb.index.size (); ++i)
      if (cb.outward.row (i).squaredNorm () == 0 ||
          (normalised.row (across[i]) - probes.row (i)).norm () > 1.5f * cb.spacing)
        judged_rows.push_back (Eigen::Index (i));
    if (judged_rows.empty ())
      throw std::invalid_argument ("the cloud has no boundary points for the adversarial constraint to judge");
    PointMatrix pts (judged_rows.size (), 3);
    for (std::size_t j = 0; j < judged_rows.size (); ++j)
    {
      const Eigen::Index i = judged_rows[j];
      pts.row (j) = normalised.row (cb.index[i]) + 0.5f * cb.spacing * cb.outward.row (i);
    }
    boundary = toTensor (pts, device);
    boundary_idx.resize (std::min<std::size_t> (judged_rows.size (), o.batch_size));
    rep.boundary_points = judged_rows.size ();
  }
  std::vector<std::int64_t> idx;
  const auto t_train = Clock::now ();
  TrainingProgress prog;
  prog.iterations = o.iterations;
  detail::LearningRateSchedule schedule (o);
  for (int it = 0; it < schedule.end (); ++it)
  {
    const double lr = schedule.rate (it);
    static_cast<torch::optim::AdamOptions &> (opt_sdf.param_groups ()[0].options ()).lr (lr);

    batches.next (idx);
    const torch::Tensor bi = torch::from_blob (idx.data (), {std::int64_t (idx.size ())}, torch::kInt64).to (device);
    const torch::Tensor q = queries.index_select (0, bi).requires_grad_ (true);
    const torch::Tensor t = targets.index_select (0, bi);

    const torch::Tensor s = impl->model->forward (q);
    const torch::Tensor grad = detail::sdfGradient (s, q, true);
    const torch::Tensor q_proj = detail::projectQueries (q, s, grad);
    const torch::Tensor pull = detail::pullLoss (q_proj, t, o.squared_pull);
    torch::Tensor loss = pull;
    prog.loss_pull = pull.item<double> ();
    prog.loss_scc = prog.loss_adv = prog.loss_disc = 0;
    if (o.use_scc)
    {
      const torch::Tensor scc = detail::signConsistencyLoss (grad, q_proj, t);
      loss = loss + o.lambda_scc * scc;
      prog.loss_scc = scc.item<double> ();
    }
    if (o.use_adl)
    {
      // Discriminator step: "real" is the on-surface prior s = 0, "fake" the SDF where it is judged: at the batch's
      // queries (the reference), at the pulled queries q′, or at a batch of the cloud's boundary points.
      torch::Tensor judged = s;
      if (o.adversarial_samples == AdversarialSamples::Projected)
        judged = impl->model->forward (q_proj);
      else if (o.adversarial_samples == AdversarialSamples::Boundary)
      {
        std::uniform_int_distribution<std::int64_t> pick (0, boundary.size (0) - 1);
        for (auto &i : boundary_idx)
          i = pick (boundary_rng);
        const torch::Tensor b =
            torch::from_blob (boundary_idx.data (), {std::int64_t (boundary_idx.size ())}, torch::kInt64).to (device);
        judged = impl->model->forward (boundary.index_select (0, b));
      }
      // The 1-Lipschitz critic sees s in units of the mean query spread σ̄, where a field's errors are O(1): on the
      // normalised scale (s ~ 10⁻³) its slope, and so the generator's gradient, would be as small as s.
      if (hinge)
        judged = judged / critic_scale;
      opt_disc.zero_grad ();
      const torch::Tensor d_real = disc.forward (real_input), d_fake = disc.forward (judged.detach ());
      const torch::Tensor l_disc = hinge ? detail::hingeCriticLoss (d_real, d_fake)
                                         : detail::discriminatorLoss (d_real, d_fake, o.half_adversarial);
      l_disc.backward ();
      opt_disc.step ();
      const torch::Tensor d_judged = disc.forward (judged);
      const torch::Tensor l_adv =
          hinge ? detail::hingeGeneratorLoss (d_judged) : detail::generatorAdversarialLoss (d_judged, o.half_adversarial);
      loss = loss + o.lambda_adv * l_adv;
      prog.loss_disc = l_disc.item<double> ();
      prog.loss_adv = l_adv.item<double> ();
    }
    opt_sdf.zero_grad ();
    loss.backward ();
    opt_sdf.step ();

    prog.loss_total = loss.item<double> ();
    prog.learning_rate = lr;
    if (!detail::finishStep (it, schedule, prog, rep, callback_, callback_interval_, t_train))
      break;
  }
  prog.elapsed_s = secondsSince (t_train);
  rep.last = prog;
  rep.training_s = prog.elapsed_s;
  impl->model->eval ();
  return NeuralSdfField (impl);
}

} // namespace pcl_neural_sdf
