#pragma once

#include <pcl_neural_sdf/mesh/point_matrix.h>

#include <Eigen/Core>

namespace pcl_neural_sdf
{
/** The reference code's normalisation: centre = bounding-box centre, divided by the largest extent, so the
  * cloud lies in [-0.5, 0.5]³ along that extent. input = normalised · scale + centre. Distances scale by
  * `scale`; directions (and SDF gradients) are unchanged. */
struct UnitBoxNormalisation
{
  Eigen::Vector3d centre = Eigen::Vector3d::Zero ();
  double scale = 1.0;
  Eigen::Vector3d box_min = Eigen::Vector3d::Constant (-0.5);  ///< the cloud's bounding box, input frame
  Eigen::Vector3d box_max = Eigen::Vector3d::Constant (0.5);

  /** Throws std::invalid_argument on an empty cloud, a non-finite coordinate or a cloud of one point. */
  static UnitBoxNormalisation fromPoints (const PointMatrix &points);

  PointMatrix toNormalised (const PointMatrix &input) const;
  PointMatrix toInput (const PointMatrix &normalised) const;
  Eigen::Vector3d pointToInput (const Eigen::Vector3d &normalised) const { return normalised * scale + centre; }
  Eigen::Vector3d pointToNormalised (const Eigen::Vector3d &input) const { return (input - centre) / scale; }
};

} // namespace pcl_neural_sdf
