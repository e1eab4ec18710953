// The freehand options of the tools (-config … -occupancy) as the library's FreehandReconstructionOptions, and the
// printing of what FreehandReconstruction does (pcl_us_reconstruct, pcl_iso_surface, pcl_contour_overlap,
// pcl_us_calibrate -mode self).
#pragma once

#include "cli/neural_options.h"

#include <pcl_neural_sdf/reconstruction/freehand_reconstruction.h>

namespace pcl_neural_sdf
{
namespace cli
{
/** The options of a tracked mask sequence: calibration (-config), output frame, frame interval, pixel selection. */
std::vector<OptionDoc> maskSequenceOptionDocs ();
/** maskSequenceOptionDocs () and the voxel grid's (-grid … -save_volume). */
std::vector<OptionDoc> freehandOptionDocs ();

/** The ISO-surface baseline's settings: -hole_radius, -sigma and (`with_level`) -iso; where the tool has other methods
  * too, the helps are prefixed "iso: " and -iso is left to the neural mesher's iso-level (`with_level` false). */
std::vector<OptionDoc> isoSurfaceOptionDocs (bool with_level);
/** `o` with the given options of isoSurfaceOptionDocs (with_level); validated (a one-line ToolError). */
IsoSurfaceOptions parseIsoSurfaceOptions (const CommandLine &args, bool with_level, IsoSurfaceOptions o = IsoSurfaceOptions ());

MaskSequenceOptions parseMaskSequenceOptions (const CommandLine &args);
/** The voxel grid's options; `input` decides what -occupancy's default means (majority for a sequence). */
VoxelisationOptions parseVoxelisationOptions (const CommandLine &args);

/** -save_cloud and -save_volume, checked writable when parsed; written by saveFreehandOutputs once the run has
  * succeeded, so a failed run leaves existing side outputs as they were. */
struct FreehandSideOutputs
{
  std::string save_cloud, save_volume;
};
FreehandSideOutputs parseFreehandSideOutputs (const CommandLine &args);
void saveFreehandOutputs (const FreehandReconstruction &r, const FreehandSideOutputs &out);

/** Phase lines on stderr through `timer` (which also keeps their seconds for -json). */
FreehandReconstruction::PhaseEvents phasePrinter (PhaseTimer &timer);
/** "warning: …" on stderr for each of the run's warnings (tracking jumps). */
void printWarnings (const std::vector<std::string> &warnings);

/** The sequence and its mapper per the -config … -labels options, timed as "loading"; warnings printed. */
MaskSequence loadMaskSequence (const CommandLine &args, const std::string &input, PhaseTimer &timer);

/** "input_cloud": frames, points, voxels, grid, filter settings of the run. */
void addFreehandJson (Json &j, const FreehandReconstruction &r);
} // namespace cli
} // namespace pcl_neural_sdf
