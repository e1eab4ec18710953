// Internal: the trainer of one kind of field (FieldType). SdfTrainer checks and normalises the cloud, then hands it
// to the trainer of options.field; each returns a model of the SdfModel interface, which SdfField evaluates, saves
// and meshes the same way whatever its kind.
#pragma once

#include <pcl_neural_sdf/mesh/point_matrix.h>
#include <pcl_neural_sdf/sdf/sdf_options.h>
#include <pcl_neural_sdf/sdf/sdf_trainer.h>

#include "sdf/sdf_network.h"

#include <memory>

namespace pcl_neural_sdf
{
namespace detail
{
/** What every kind of trainer is given besides the points. */
struct TrainingSetup
{
  const SdfOptions &options;
  torch::Device device;
  const ProgressCallback &callback;
  int callback_interval;
  const PointMatrix *normals = nullptr;  ///< unit, one per point, outward; used by the grid's start (nullptr = none)
};

class FieldTrainer
{
public:
  virtual ~FieldTrainer () = default;
  /** Learns a field of `normalised` points (the unit box of UnitBoxNormalisation), from `start` (a model of the same
    * normalisation to continue) or from the kind's own start when null. Fills `rep` (point_spacing among it) and
    * returns the model on the setup's device, in eval mode. Throws std::invalid_argument on input it cannot learn. */
  virtual std::shared_ptr<SdfModel> train (const PointMatrix &normalised, const SdfModel *start,
                                           TrainingReport &rep) const = 0;

  /** The trainer of setup.options.field. */
  static std::unique_ptr<FieldTrainer> make (const TrainingSetup &setup);

protected:
  explicit FieldTrainer (const TrainingSetup &setup) : setup_ (setup) {}
  TrainingSetup setup_;
};

/** The grid field (FieldType::Grid, grid_field_trainer.cpp): GridPull's pull loss and SCC on the nodes of a grid of
  * the cloud's spacing, from its warm start; no LibTorch in training. The trained grid becomes a GridSdf model. A
  * `start` is refused (a grid trains from its own warm start); throws EnclosesNoVolume where the cloud has no inside
  * at the grid's spacing. */
class GridFieldTrainer : public FieldTrainer
{
public:
  explicit GridFieldTrainer (const TrainingSetup &setup) : FieldTrainer (setup) {}
  std::shared_ptr<SdfModel> train (const PointMatrix &normalised, const SdfModel *start,
                                   TrainingReport &rep) const override;
};

/** The network (FieldType::Mlp, network_field_trainer.cpp): the pull loss, SCC and OSC-ADL on an MLP with LibTorch,
  * on any device, from the geometric init (a sphere), optionally warm-started from the occupancy's signed distance
  * (NetworkOptions::warm_start_steps), or from a copy of `start` (the caller's is left as it was). */
class NetworkFieldTrainer : public FieldTrainer
{
public:
  explicit NetworkFieldTrainer (const TrainingSetup &setup) : FieldTrainer (setup) {}
  std::shared_ptr<SdfModel> train (const PointMatrix &normalised, const SdfModel *start,
                                   TrainingReport &rep) const override;
};

} // namespace detail
} // namespace pcl_neural_sdf
