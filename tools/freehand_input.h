// Freehand input shared by pcl_us_reconstruct and pcl_iso_surface: sequence (+ config) → Eq. 1 → voxel grid.
#pragma once

#include "neural_options.h"

#include <pcl_neural_sdf/filters/voxel_occupancy.h>
#include <pcl_neural_sdf/freehand/mask_to_points.h>

namespace pcl_neural_sdf
{
namespace tools
{
std::vector<OptionDoc> freehandOptionDocs ();

struct FreehandInput
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr raw;     ///< Eq. 1 points (or the input cloud)
  pcl::PointCloud<pcl::PointXYZ>::Ptr voxels;  ///< the volumetric (or surface) point cloud
  OccupancyVolume volume;
  MaskToPointCloud::Stats stats;
  bool from_sequence = false;
};

/** A tracked sequence (.mha/.nrrd, with -config or an ImageToProbe field) or a point cloud → voxelised cloud, per the
  * freehand options. Prints what it did; throws ToolError naming the file on any problem. */
FreehandInput loadFreehandInput (int argc, char **argv, const std::string &input, PhaseTimer &timer);

void addFreehandJson (Json &j, const FreehandInput &in, int argc, char **argv);
} // namespace tools
} // namespace pcl_neural_sdf
