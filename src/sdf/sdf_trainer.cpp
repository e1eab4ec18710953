#include <pcl_neural_sdf/sdf/sdf_trainer.h>
#include <pcl_neural_sdf/mesh/point_spread.h>

#include "sdf/field_trainer.h"
#include "sdf/sdf_field_impl.h"
#include "sdf/training_schedule.h"

namespace pcl_neural_sdf
{
SdfField
SdfTrainer::train (const PointMatrix &points, TrainingReport *report) const
{
  return train (points, SdfField (), report);
}

SdfField
SdfTrainer::train (const PointMatrix &points, const SdfField &start, TrainingReport *report) const
{
  const SdfOptions &o = options_;
  o.validate ();
  TrainingReport local;
  TrainingReport &rep = report ? *report : local;
  rep = TrainingReport ();
  rep.input_points = points.rows ();

  // Checked and normalised before any LibTorch work, so bad input fails fast.
  const UnitBoxNormalisation norm = start.empty () ? UnitBoxNormalisation::fromPoints (points) : start.normalisation ();
  if (start.empty ())  // a flat or far-flung cloud would size the grid and the samples from a box that is not the object
    checkPointsSpanAVolume (measurePointSpread (points.data (), std::size_t (points.rows ()), 3));
  detail::requireMoreThanKnn (std::size_t (points.rows ()), "points", o);
  const torch::Device device = detail::parseDevice (o.device);
  detail::configureThreads (o.threads);

  const detail::TrainingSetup setup{o, device, callback_, callback_interval_};
  auto impl = std::make_shared<SdfField::Impl> ();
  impl->norm = norm;
  impl->device = device;
  impl->model = detail::FieldTrainer::make (setup)->train (norm.toNormalised (points),
                                                            start.empty () ? nullptr : start.impl ()->model.get (), rep);
  impl->point_spacing = rep.point_spacing;
  return SdfField (impl);
}

} // namespace pcl_neural_sdf
