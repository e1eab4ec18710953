// Freehand input shared by the tools: sequence (+ config) → Eq. 1 → voxel grid (pcl_us_reconstruct, pcl_iso_surface);
// sequence + calibration + pixel selection alone (pcl_contour_overlap, pcl_us_calibrate -mode self).
#pragma once

#include "neural_options.h"

#include <pcl_neural_sdf/filters/voxel_occupancy.h>
#include <pcl_neural_sdf/freehand/majority_occupancy.h>
#include <pcl_neural_sdf/freehand/mask_to_points.h>

namespace pcl_neural_sdf
{
namespace tools
{
/** The options of a tracked mask sequence: calibration (-config), output frame, frame interval, pixel selection. */
std::vector<OptionDoc> maskSequenceOptionDocs ();
/** maskSequenceOptionDocs () and the voxel grid's. */
std::vector<OptionDoc> freehandOptionDocs ();

struct MaskSequence
{
  TrackedSequence sequence;
  MaskToPointCloud mapper;         ///< ImageToProbe, frame, interval and pixel selection from the options
  std::string calibration_source;  ///< the file the ImageToProbe came from (config or sequence)
};

/** A tracked sequence (.mha/.nrrd) and its calibration (-config, or an ImageToProbe field) with the mask options.
  * Throws ToolError naming the file on any problem. */
MaskSequence loadMaskSequence (int argc, char **argv, const std::string &input, PhaseTimer &timer);

struct FreehandInput
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr raw;     ///< Eq. 1 points (or the input cloud)
  pcl::PointCloud<pcl::PointXYZ>::Ptr voxels;  ///< the volumetric (or surface) point cloud
  OccupancyVolume volume;
  MaskToPointCloud::Stats stats;
  std::size_t min_component = 0;               ///< the -min_component in use (voxels)
  std::string occupancy = "union";             ///< -occupancy: union | majority
  bool from_sequence = false;
  std::string save_cloud, save_volume;         ///< -save_cloud, -save_volume (checked writable, not yet written)
};

/** A tracked sequence (.mha/.nrrd, with -config or an ImageToProbe field) or a point cloud → voxelised cloud, per the
  * freehand options. Prints what it did; throws ToolError naming the file on any problem. */
FreehandInput loadFreehandInput (int argc, char **argv, const std::string &input, PhaseTimer &timer);

/** Writes -save_cloud and -save_volume (each to a temporary name, then renamed): called once the run has succeeded,
  * so a failed run leaves existing side outputs as they were. */
void saveFreehandOutputs (const FreehandInput &in);

void addFreehandJson (Json &j, const FreehandInput &in, int argc, char **argv);
} // namespace tools
} // namespace pcl_neural_sdf
