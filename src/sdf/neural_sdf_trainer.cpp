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

  detail::Discriminator disc (o.disc_hidden_layers, o.disc_width, o.disc_leaky_slope, o.disc_init);
  disc.to (device);
  torch::optim::Adam opt_sdf (impl->model->parameters (),
                              torch::optim::AdamOptions (o.learning_rate).betas ({o.adam_beta1, o.adam_beta2}));
  torch::optim::Adam opt_disc (disc.parameters (),
                               torch::optim::AdamOptions (o.disc_learning_rate).betas ({o.adam_beta1, o.adam_beta2}));
  const torch::Tensor real_input = torch::zeros ({1, 1}, torch::TensorOptions ().device (device));

  detail::BatchSelector batches (samples.queries.rows (), o, o.seed + 1);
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
      // Discriminator step: "real" is the on-surface prior s = 0, "fake" the SDF at the batch's queries (the
      // reference) or at the pulled queries q′.
      const torch::Tensor judged =
          o.adversarial_samples == AdversarialSamples::Projected ? impl->model->forward (q_proj) : s;
      opt_disc.zero_grad ();
      const torch::Tensor l_disc = detail::discriminatorLoss (disc.forward (real_input), disc.forward (judged.detach ()),
                                                              o.half_adversarial);
      l_disc.backward ();
      opt_disc.step ();
      const torch::Tensor l_adv = detail::generatorAdversarialLoss (disc.forward (judged), o.half_adversarial);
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
