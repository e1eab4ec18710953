#pragma once

#include <pcl/PolygonMesh.h>

#include <Eigen/Core>

#include <array>
#include <cstdint>

namespace pcl_neural_sdf
{
/** The one distance colour scale of the project (coloured meshes, .png pictures, their scalar bars): blue at 0,
  * green at max / 2, red at and beyond max, linear in between. Negative or NaN distances are blue. */
std::array<std::uint8_t, 3> distanceColour (double distance, double max);

/** `mesh` with per-vertex colours (x y z r g b) from one distance per vertex on distanceColour's scale. Throws
  * std::invalid_argument when the counts differ or max is not positive. */
pcl::PolygonMesh colourByDistance (const pcl::PolygonMesh &mesh, const Eigen::VectorXd &distances, double max);
} // namespace pcl_neural_sdf
