#include <pcl_neural_sdf/sdf/sdf_trainer.h>
#include <pcl_neural_sdf/mesh/point_spread.h>

#include "sdf/field_trainer.h"
#include "sdf/sdf_field_impl.h"
#include "sdf/training_schedule.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace pcl_neural_sdf
{
std::unique_ptr<detail::FieldTrainer>
detail::FieldTrainer::make (const TrainingSetup &setup)
{
  if (setup.options.field == FieldType::Grid)
    return std::make_unique<GridFieldTrainer> (setup);
  return std::make_unique<NetworkFieldTrainer> (setup);
}

namespace
{
/** The normals scaled to unit length; throws on a count that is not the points' or a zero / non-finite one. */
PointMatrix
unitNormals (const PointMatrix &normals, Eigen::Index points)
{
  if (normals.rows () != points)
    throw std::invalid_argument (std::to_string (normals.rows ()) + " normals for " + std::to_string (points) +
                                 " points");
  PointMatrix unit (normals.rows (), 3);
  std::size_t bad = 0;
  for (Eigen::Index i = 0; i < normals.rows (); ++i)
  {
    const float n = normals.row (i).norm ();
    const bool ok = n > 1e-20f && std::isfinite (n);
    bad += !ok;
    unit.row (i) = ok ? Eigen::RowVector3f (normals.row (i) / n) : Eigen::RowVector3f::Zero ();
  }
  if (bad > 0)
    throw std::invalid_argument (std::to_string (bad) + " of " + std::to_string (normals.rows ()) +
                                 " normals are of zero length or not finite");
  return unit;
}
} // namespace

SdfField
SdfTrainer::train (const PointMatrix &points, TrainingReport *report) const
{
  return trainWith (points, nullptr, SdfField (), report);
}

SdfField
SdfTrainer::train (const PointMatrix &points, const PointMatrix &normals, TrainingReport *report) const
{
  const PointMatrix unit = unitNormals (normals, points.rows ());
  return trainWith (points, &unit, SdfField (), report);
}

SdfField
SdfTrainer::train (PointMatrix &&points, TrainingReport *report) const
{
  return trainWith (points, nullptr, SdfField (), report, &points);
}

SdfField
SdfTrainer::train (PointMatrix &&points, const PointMatrix &normals, TrainingReport *report) const
{
  const PointMatrix unit = unitNormals (normals, points.rows ());
  return trainWith (points, &unit, SdfField (), report, &points);
}

SdfField
SdfTrainer::train (const PointMatrix &points, const SdfField &start, TrainingReport *report) const
{
  return trainWith (points, nullptr, start, report);
}

SdfField
SdfTrainer::trainWith (const PointMatrix &points, const PointMatrix *normals, const SdfField &start, TrainingReport *report,
                       PointMatrix *release) const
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

  const detail::TrainingSetup setup{o, device, callback_, callback_interval_, normals};
  auto impl = std::make_shared<SdfField::Impl> ();
  impl->norm = norm;
  impl->device = device;
  PointMatrix normalised = norm.toNormalised (points);
  if (release)
    PointMatrix ().swap (*release);
  impl->model = detail::FieldTrainer::make (setup)->train (normalised, start.empty () ? nullptr : start.impl ()->model.get (), rep);
  impl->point_spacing = rep.point_spacing;
  return SdfField (impl);
}

} // namespace pcl_neural_sdf
