// Internal: what a SdfField holds.
#pragma once

#include <pcl_neural_sdf/sdf/sdf_field.h>

#include "sdf/sdf_network.h"

namespace pcl_neural_sdf
{
struct SdfField::Impl
{
  std::shared_ptr<detail::SdfModel> model;
  UnitBoxNormalisation norm;
  torch::Device device{torch::kCPU};
  double point_spacing = 0;  ///< training cloud's median nearest-neighbour distance, normalised; 0 = unknown
};
} // namespace pcl_neural_sdf
