// Internal: the learning-rate schedule and the batch choice of the reference, shared by the MLP and the grid learners.
#pragma once

#include <pcl_neural_sdf/sdf/sdf_options.h>
#include <pcl_neural_sdf/sdf/sdf_trainer.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
using Clock = std::chrono::steady_clock;

inline double
secondsSince (Clock::time_point t0)
{
  return std::chrono::duration<double> (Clock::now () - t0).count ();
}

/** Either learner's check before its σ search (the knn_k-th neighbour of each point): `count` `what` ("points",
  * "boundary points") are more than knn_k, or std::invalid_argument says how many are needed. */
inline void
requireMoreThanKnn (std::size_t count, const char *what, const SdfOptions &o)
{
  if (count <= std::size_t (o.sampling.knn_k))
    throw std::invalid_argument ("the point cloud has " + std::to_string (count) + " " + what +
                                 "; at least knn_k + 1 = " + std::to_string (o.sampling.knn_k + 1) + " are needed");
}

/** Linear warm-up then cosine decay to 0 (the reference schedule); with convergence detection, once the pull
  * loss has stopped improving, a linear decay from the rate reached to 0 over one more window, then the end. */
class LearningRateSchedule
{
public:
  explicit LearningRateSchedule (const SdfOptions &o) : o_ (o), end_ (o.schedule.iterations) {}

  double rate (int it) const
  {
    if (decay_start_ >= 0)
      return decay_rate_ * double (end_ - it) / double (end_ - decay_start_);
    if (it < o_.schedule.warmup_iterations)
      return o_.schedule.learning_rate * double (it + 1) / double (o_.schedule.warmup_iterations);
    const int span = std::max (1, o_.schedule.iterations - o_.schedule.warmup_iterations);
    const double progress = std::min (1.0, double (it - o_.schedule.warmup_iterations) / double (span));
    return o_.schedule.learning_rate * 0.5 * (1.0 + std::cos (M_PI * progress));
  }

  /** Called after each step with its pull loss; returns true when convergence was detected at this step. */
  bool observe (int it, double pull)
  {
    if (o_.schedule.plateau_window <= 0 || decay_start_ >= 0 || it < o_.schedule.warmup_iterations)
      return false;
    window_sum_ += pull;
    if (++window_count_ < o_.schedule.plateau_window)
      return false;
    const double mean = window_sum_ / window_count_;
    window_sum_ = 0;
    window_count_ = 0;
    const bool plateau = previous_mean_ > 0 && (previous_mean_ - mean) < o_.schedule.plateau_tolerance * previous_mean_;
    previous_mean_ = mean;
    if (!plateau || it + 1 >= end_)
      return false;
    decay_rate_ = rate (it);
    decay_start_ = it + 1;
    end_ = std::min (end_, decay_start_ + o_.schedule.plateau_window);
    return true;
  }
  int end () const { return end_; }

private:
  const SdfOptions &o_;
  int end_;
  int decay_start_ = -1;
  double decay_rate_ = 0;
  double window_sum_ = 0, previous_mean_ = 0;
  int window_count_ = 0;
};

/** A batch as in the reference: a random residue class mod m, then batch_size random indices of it. */
class BatchSelector
{
public:
  BatchSelector (std::int64_t num_queries, const SdfOptions &o, std::uint64_t seed)
    : n_ (num_queries), m_ (std::min<std::int64_t> (o.schedule.batch_residue_classes, num_queries)), batch_ (o.schedule.batch_size),
      rng_ (seed)
  {
  }
  void next (std::vector<std::int64_t> &idx)
  {
    const std::int64_t r = std::uniform_int_distribution<std::int64_t> (0, m_ - 1) (rng_);
    const std::int64_t cls = (n_ - r + m_ - 1) / m_;  // size of residue class r
    idx.resize (batch_);
    std::uniform_int_distribution<std::int64_t> pick (0, cls - 1);
    for (auto &i : idx)
      i = r + m_ * pick (rng_);
  }

private:
  std::int64_t n_, m_, batch_;
  std::mt19937_64 rng_;
};

/** The bookkeeping after step `it` (0-based) of either learner, its losses and rate already in `prog`: convergence
  * detection, the report, the callback every `interval` steps. Returns false when the callback stopped training. */
inline bool
finishStep (int it, LearningRateSchedule &schedule, TrainingProgress &prog, TrainingReport &rep,
            const ProgressCallback &callback, int interval, std::chrono::steady_clock::time_point t_train)
{
  if (schedule.observe (it, prog.loss_pull))
  {
    rep.converged_at = it + 1;
    prog.iterations = schedule.end ();
  }
  prog.iteration = it + 1;
  rep.iterations_run = it + 1;
  if (!callback || (prog.iteration % interval != 0 && prog.iteration != prog.iterations))
    return true;
  prog.elapsed_s = std::chrono::duration<double> (std::chrono::steady_clock::now () - t_train).count ();
  prog.eta_s = prog.elapsed_s / prog.iteration * (prog.iterations - prog.iteration);
  if (callback (prog))
    return true;
  rep.stopped_early = prog.iteration < prog.iterations;
  return false;
}
} // namespace detail
} // namespace pcl_neural_sdf
