#pragma once

#include <Eigen/Core>

namespace pcl_neural_sdf
{
/** N×3 row-major float points: the layout a tensor of shape (N, 3) has, so no copy is needed. */
using PointMatrix = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;
} // namespace pcl_neural_sdf
