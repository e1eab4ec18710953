#include "sdf/field_trainer.h"

#include <pcl_neural_sdf/sdf/query_sampling.h>

#include "sdf/grid_pull.h"
#include "sdf/losses.h"
#include "sdf/training_schedule.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>

namespace pcl_neural_sdf
{
namespace detail
{
namespace
{
torch::Tensor
toTensor (const PointMatrix &m, const torch::Device &device)
{
  return torch::from_blob (const_cast<float *> (m.data ()), {m.rows (), 3}, torch::kFloat32).clone ().to (device);
}
/** Where -adl_samples boundary judges s (normalised cloud in, points out). Found in the whole cloud, not the
  * downsampled centres: sparse centres' neighbourhoods reach deep inside, so interior points would be judged "on the
  * surface". 26 neighbours = a voxel lattice's 3×3×3 cube, so on a voxelised cloud exactly the outer layer is found.
  * A voxel centre lies half a voxel inside the mask's boundary: the judged point is moved there, half the point
  * spacing outward. Points facing a gap of two spacings or less (a cavity the pull loss closes: a lost frame or
  * dropout inside a solid) are not judged: s = 0 there blew inner bubbles (measured on the vertebra). The probe 2
  * spacings outward finds the far wall within 1.5 (not 1: a lattice's k-NN ties tilt the outward direction by up to
  * 20°). */
PointMatrix
judgedBoundaryPoints (const PointMatrix &normalised, int threads)
{
  const CloudBoundary cb = boundaryPoints (normalised, std::min<int> (26, int (normalised.rows ()) - 1), threads);
  PointMatrix probes (cb.index.size (), 3);
  for (std::size_t i = 0; i < cb.index.size (); ++i)
    probes.row (i) = normalised.row (cb.index[i]) + 2.f * cb.spacing * cb.outward.row (i);
  const std::vector<int> across = nearestNeighbours (normalised, probes, threads);
  std::vector<Eigen::Index> judged;
  for (std::size_t i = 0; i < cb.index.size (); ++i)
    if (cb.outward.row (i).squaredNorm () == 0 ||
        (normalised.row (across[i]) - probes.row (i)).norm () > 1.5f * cb.spacing)
      judged.push_back (Eigen::Index (i));
  if (judged.empty ())
    throw std::invalid_argument ("the cloud has no boundary points for the adversarial constraint to judge");
  PointMatrix pts (judged.size (), 3);
  for (std::size_t j = 0; j < judged.size (); ++j)
    pts.row (j) = normalised.row (cb.index[judged[j]]) + 0.5f * cb.spacing * cb.outward.row (judged[j]);
  return pts;
}

/** OSC-ADL: the discriminator, its optimiser and where it judges s. Built before training whether or not the
  * constraint is on, as the reference does (the discriminator's init draws from the global generator). */
class OnSurfaceConstraint
{
public:
  OnSurfaceConstraint (const SdfOptions &o, const QuerySamples &samples, const PointMatrix &normalised_cloud,
                       const torch::Device &device, TrainingReport &rep)
    : o_ (o), device_ (device), hinge_ (o.losses.adversarial_loss == AdversarialLoss::Hinge),
      critic_scale_ (std::max (1e-12, double (samples.sigma.mean ()) * o.sampling.sigma_scale)), rng_ (o.seed + 2)
  {
    disc_ = std::make_shared<Discriminator> (o.discriminator.hidden_layers, o.discriminator.width, o.discriminator.leaky_slope,
                                                     o.discriminator.init, hinge_);
    disc_->to (device);
    opt_ = std::make_unique<torch::optim::Adam> (
        disc_->parameters (), torch::optim::AdamOptions (o.discriminator.learning_rate).betas ({o.schedule.adam_beta1, o.schedule.adam_beta2}));
    real_ = torch::zeros ({1, 1}, torch::TensorOptions ().device (device));
    if (o.losses.use_adl && o.losses.adversarial_samples == AdversarialSamples::Boundary)
    {
      const PointMatrix pts = judgedBoundaryPoints (normalised_cloud, o.threads);
      boundary_ = toTensor (pts, device);
      // A batch of them per step: as many as the queries, at most all.
      idx_.resize (std::min<std::size_t> (pts.rows (), o.schedule.batch_size));
      rep.boundary_points = pts.rows ();
    }
  }

  /** One round: a discriminator step, then the generator's loss (unweighted) for the SDF's step. "Real" is the
    * on-surface prior s = 0, "fake" the SDF where it is judged: at the batch's queries q (s given, the reference), at
    * the pulled queries q′, or at a batch of the cloud's boundary points. */
  torch::Tensor step (SdfModel &model, const torch::Tensor &s, const torch::Tensor &q_proj, TrainingProgress &prog)
  {
    torch::Tensor judged = s;
    if (o_.losses.adversarial_samples == AdversarialSamples::Projected)
      judged = model.forward (q_proj);
    else if (o_.losses.adversarial_samples == AdversarialSamples::Boundary)
    {
      std::uniform_int_distribution<std::int64_t> pick (0, boundary_.size (0) - 1);
      for (auto &i : idx_)
        i = pick (rng_);
      judged = model.forward (boundary_.index_select (0, indexTensor (idx_, device_)));
    }
    // The 1-Lipschitz critic sees s in units of the mean query spread σ̄, where a field's errors are O(1): on the
    // normalised scale (s ~ 10⁻³) its slope, and so the generator's gradient, would be as small as s.
    if (hinge_)
      judged = judged / critic_scale_;
    opt_->zero_grad ();
    const torch::Tensor d_real = disc_->forward (real_), d_fake = disc_->forward (judged.detach ());
    const torch::Tensor l_disc = hinge_ ? hingeCriticLoss (d_real, d_fake)
                                        : discriminatorLoss (d_real, d_fake, o_.losses.half_adversarial);
    l_disc.backward ();
    opt_->step ();
    const torch::Tensor d_judged = disc_->forward (judged);
    const torch::Tensor l_adv = hinge_ ? hingeGeneratorLoss (d_judged)
                                       : generatorAdversarialLoss (d_judged, o_.losses.half_adversarial);
    prog.loss_disc = l_disc.item<double> ();
    prog.loss_adv = l_adv.item<double> ();
    return l_adv;
  }

private:
  const SdfOptions &o_;
  torch::Device device_;
  bool hinge_;
  double critic_scale_;
  std::shared_ptr<Discriminator> disc_;
  std::unique_ptr<torch::optim::Adam> opt_;
  torch::Tensor real_, boundary_;
  std::mt19937_64 rng_;
  std::vector<std::int64_t> idx_;
};
/** The warm start (options.network.warm_start_steps): the network fitted, by L1 at the queries (near the cloud and the
  * uniform ones), to the signed distance of the cloud's occupancy — the grid field's start, with its closing and a
  * blur of warm_start_blur cells. The pull loss is blind to the sign (s and −s pull a query to the same point), so
  * without this, which side is inside is the initial sphere's: a canal around the box centre stays filled. */
void
fitOccupancyDistance (SdfModel &model, const PointMatrix &normalised, const QuerySamples &samples,
                      const torch::Tensor &queries, const torch::Device &device, const SdfOptions &o,
                      TrainingReport &rep)
{
  const auto t0 = Clock::now ();
  SdfOptions go = o;
  go.grid.init_blur = o.network.warm_start_blur;
  SdfGrid grid;
  try
  {
    grid = GridPull (go).initialGrid (normalised);
  }
  catch (const std::invalid_argument &e)
  {
    rep.warm_start_skipped = e.what ();
    return;
  }
  std::vector<float> d (std::size_t (samples.queries.rows ()));
  for (Eigen::Index i = 0; i < samples.queries.rows (); ++i)
    d[std::size_t (i)] = grid.sample (samples.queries.row (i).data ());
  const torch::Tensor target = torch::from_blob (d.data (), {std::int64_t (d.size ()), 1}, torch::kFloat32).clone ().to (device);
  torch::optim::Adam opt (model.parameters (), torch::optim::AdamOptions (o.schedule.learning_rate).betas ({o.schedule.adam_beta1, o.schedule.adam_beta2}));
  BatchSelector batches (samples.queries.rows (), o, o.seed + 2);
  std::vector<std::int64_t> idx;
  for (int it = 0; it < o.network.warm_start_steps; ++it)
  {
    batches.next (idx);
    const torch::Tensor bi = indexTensor (idx, device);
    const torch::Tensor loss = (model.forward (queries.index_select (0, bi)) - target.index_select (0, bi)).abs ().mean ();
    opt.zero_grad ();
    loss.backward ();
    opt.step ();
    rep.warm_start_loss = loss.item<double> ();
  }
  rep.warm_start_steps = o.network.warm_start_steps;
  rep.warm_start_s = secondsSince (t0);
}
/** The queries and their targets (QuerySampler), from the cloud's boundary points only with -boundary_only. */
QuerySamples
sampleQueries (PointMatrix &normalised, const SdfOptions &o, TrainingReport &rep)
{
  const auto t0 = Clock::now ();
  if (o.sampling.boundary_only)
  {
    const CloudBoundary cb = boundaryPoints (normalised, std::min<int> (26, int (normalised.rows ()) - 1), o.threads);
    requireMoreThanKnn (cb.index.size (), "boundary points", o);
    normalised = PointMatrix (normalised (cb.index, Eigen::all));  // a copy first: the rows are read from itself
  }
  QuerySamples samples = QuerySampler (o).sample (normalised, o.seed);
  rep.training_points = samples.centres.rows ();
  rep.num_queries = samples.queries.rows ();
  rep.num_uniform_queries = samples.num_uniform;
  rep.point_spacing = samples.spacing;
  rep.lambda_scc = o.losses.use_scc ? o.losses.sccWeight (samples.spacing) : 0.0;
  rep.sampling_s = secondsSince (t0);
  return samples;
}

/** A fresh network (the geometric init), or a copy of `start` so the caller's field is left as it was. */
std::shared_ptr<SdfModel>
startingModel (const SdfOptions &o, const SdfModel *start, const torch::Device &device)
{
  std::shared_ptr<SdfModel> model;
  if (!start)
    model = makeSdfModel (o);
  else
  {
    model = makeSdfModel (start->architecture ());
    torch::NoGradGuard ng;
    auto dst = model->named_parameters ();
    for (const auto &p : start->named_parameters ())
      dst[p.key ()].copy_ (p.value ().to (torch::kCPU));
  }
  model->to (device);
  model->train ();
  return model;
}

/** One step's generator objective at a batch: the pull loss, + λ_scc·SCC, + λ_adv·OSC-ADL (which also steps the
  * discriminator); the terms go to `prog`. */
torch::Tensor
generatorLoss (SdfModel &model, const torch::Tensor &q, const torch::Tensor &t, const SdfOptions &o, double lambda_scc,
               OnSurfaceConstraint &osc, TrainingProgress &prog)
{
  const torch::Tensor s = model.forward (q);
  const torch::Tensor grad = sdfGradient (s, q, true);
  const torch::Tensor q_proj = projectQueries (q, s, grad);
  const torch::Tensor pull = pullLoss (q_proj, t, o.losses.squared_pull);
  torch::Tensor loss = pull;
  prog.loss_pull = pull.item<double> ();
  prog.loss_scc = prog.loss_adv = prog.loss_disc = 0;
  if (o.losses.use_scc)
  {
    const torch::Tensor scc = signConsistencyLoss (grad, q_proj, t);
    loss = loss + lambda_scc * scc;
    prog.loss_scc = scc.item<double> ();
  }
  if (o.losses.use_adl)
    loss = loss + o.losses.lambda_adv * osc.step (model, s, q_proj, prog);
  return loss;
}
} // namespace

std::shared_ptr<SdfModel>
NetworkFieldTrainer::train (const PointMatrix &points, const SdfModel *start, TrainingReport &rep) const
{
  const SdfOptions &o = setup_.options;
  const torch::Device &device = setup_.device;
  torch::manual_seed (o.seed);
  PointMatrix normalised = points;
  const QuerySamples samples = sampleQueries (normalised, o, rep);
  const torch::Tensor queries = toTensor (samples.queries, device);
  const torch::Tensor targets = toTensor (samples.targets, device);

  std::shared_ptr<SdfModel> model = startingModel (o, start, device);
  if (o.network.warm_start_steps > 0 && !start)
    fitOccupancyDistance (*model, normalised, samples, queries, device, o, rep);

  OnSurfaceConstraint osc (o, samples, normalised, device, rep);
  torch::optim::Adam opt_sdf (model->parameters (),
                              torch::optim::AdamOptions (o.schedule.learning_rate).betas ({o.schedule.adam_beta1, o.schedule.adam_beta2}));
  BatchSelector batches (samples.queries.rows (), o, o.seed + 1);
  std::vector<std::int64_t> idx;
  const auto t_train = Clock::now ();
  TrainingProgress prog;
  prog.iterations = o.schedule.iterations;
  LearningRateSchedule schedule (o);
  for (int it = 0; it < schedule.end (); ++it)
  {
    const double lr = schedule.rate (it);
    static_cast<torch::optim::AdamOptions &> (opt_sdf.param_groups ()[0].options ()).lr (lr);
    batches.next (idx);
    const torch::Tensor bi = indexTensor (idx, device);
    const torch::Tensor q = queries.index_select (0, bi).requires_grad_ (true);
    const torch::Tensor loss = generatorLoss (*model, q, targets.index_select (0, bi), o, rep.lambda_scc, osc, prog);
    opt_sdf.zero_grad ();
    loss.backward ();
    opt_sdf.step ();
    prog.loss_total = loss.item<double> ();
    prog.learning_rate = lr;
    if (!finishStep (it, schedule, prog, rep, setup_.callback, setup_.callback_interval, t_train))
      break;
  }
  prog.elapsed_s = secondsSince (t_train);
  rep.last = prog;
  rep.training_s = prog.elapsed_s + rep.warm_start_s;
  model->eval ();
  return model;
}

} // namespace detail
} // namespace pcl_neural_sdf
