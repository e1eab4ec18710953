// Scalar volumes to files (the occupancy counts of a voxel grid, for 3D Slicer / ParaView / ITK-SNAP).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** A regular grid of unsigned counts, x fastest: `dims` nodes, cubic `spacing` (mm), `origin` = the first node's
  * position (mm, in the frame of the data). */
struct CountVolumeView
{
  Eigen::Vector3i dims;
  double spacing;
  Eigen::Vector3d origin;
  const std::vector<std::uint32_t> &values;
};

/** VTK XML image (.vti, the point array `name`) or MetaImage (.mha, MET_UINT, one file) by the extension, atomically
  * (writeAtomically). Throws std::runtime_error naming the file: another extension, values that do not fill the grid,
  * a failed write. */
void writeCountVolume (const std::string &path, const CountVolumeView &volume, const std::string &name);
} // namespace pcl_neural_sdf
