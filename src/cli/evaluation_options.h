// The evaluation's settings as command-line options (pcl_mesh_distance; any tool that compares surfaces).
#pragma once

#include "cli/tool_common.h"
#include <pcl_neural_sdf/evaluation/surface_distance.h>

#include <vector>

namespace pcl_neural_sdf
{
namespace cli
{
/** -samples (points per mesh), -repeats and -keep (the paper's protocol), -seed: SurfaceDistanceOptions' members,
  * their defaults and ranges. */
std::vector<OptionDoc> surfaceDistanceOptionDocs ();
SurfaceDistanceOptions parseSurfaceDistanceOptions (const CommandLine &args);
} // namespace cli
} // namespace pcl_neural_sdf
