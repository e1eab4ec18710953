// Internal: the grid field as a LibTorch module, so a trained grid is evaluated, differentiated, saved, loaded and
// meshed as the MLP is (SdfField). Training does not go through it (sdf/grid_pull.h).
#pragma once

#include "sdf/sdf_network.h"

#include <Eigen/Core>

#include <array>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
/** s(x) = trilinear interpolation of the node values (normalised units), clamped to the grid, plus the distance to
  * the grid's box outside it. Node (i, j, k) at origin + cell·(i, j, k); one parameter "grid" of shape (nz, ny, nx). */
class GridSdf : public SdfModel
{
public:
  GridSdf (const std::array<int, 3> &dims, const Eigen::Vector3d &origin, double cell);
  /** Node values, x fastest (SdfGrid::values). */
  void setValues (const std::vector<float> &values);
  torch::Tensor forward (const torch::Tensor &x) override;
  std::map<std::string, std::string> architecture () const override;

private:
  std::array<int, 3> dims_;
  Eigen::Vector3d origin_;
  double cell_;
  torch::Tensor grid_;
};

/** The architecture keys of a saved grid → a model of that size (values to be loaded); throws std::runtime_error
  * naming the key that is missing or out of range. */
std::shared_ptr<SdfModel> makeGridSdf (const std::map<std::string, std::string> &architecture);

} // namespace detail
} // namespace pcl_neural_sdf
