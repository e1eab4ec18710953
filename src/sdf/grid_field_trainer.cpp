#include "sdf/field_trainer.h"
#include "sdf/grid_pull.h"
#include "sdf/grid_sdf.h"

#include <stdexcept>

namespace pcl_neural_sdf
{
namespace detail
{
std::shared_ptr<SdfModel>
GridFieldTrainer::train (const PointMatrix &normalised, const SdfModel *start, TrainingReport &rep) const
{
  if (start)
    throw std::invalid_argument ("a grid field trains from its own warm start; continuing a saved field needs a network");
  const SdfGrid grid = GridPull (setup_.options).train (normalised, rep, setup_.callback, setup_.callback_interval,
                                                      setup_.normals);
  auto model = std::make_shared<GridSdf> (grid.dims, grid.origin, grid.cell);
  model->setValues (grid.values);
  model->to (setup_.device);
  model->eval ();
  return model;
}

} // namespace detail
} // namespace pcl_neural_sdf
