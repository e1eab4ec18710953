// Options shared by the tools that run the neural reconstruction (pcl_neural_surface, pcl_us_reconstruct).
#pragma once

#include "cli/tool_common.h"

#include <pcl_neural_sdf/sdf/sdf_options.h>
#include <pcl_neural_sdf/sdf/sdf_trainer.h>
#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/surface/neural_implicit_surface.h>

#include <optional>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
namespace cli
{
/** The learner's and mesher's options with their defaults. */
std::vector<OptionDoc> neuralOptionDocs ();
/** The preset named by -preset (default `default_preset`; "auto" resolved for -device, the name written to
  * `resolved_preset`), then every flag of neuralOptionDocs(). On a CPU "auto" is the grid — or small_network when a network's
  * option (-hidden_layers, -adl, -boundary_only, ... or -field mlp) is given; with the grid, `fallback` gets the same
  * flags on small_network, for a cloud that encloses no volume (NeuralImplicitSurface::setFallbackOptions). */
SdfOptions parseNeuralOptions (const CommandLine &args, const std::string &default_preset = "auto",
                                     std::string *resolved_preset = nullptr,
                                     std::optional<SdfOptions> *fallback = nullptr);
Json settingsJson (const SdfOptions &o, const std::string &preset);
/** settingsJson of what the last reconstruction used: `preset` (as parsed), or the fallback's when it ran. */
template <typename PointT>
Json usedSettingsJson (const pcl::NeuralImplicitSurface<PointT> &nis, const std::string &preset);
/** A progress line (iteration, losses, lr, ETA) on stderr; returns false once Ctrl-C was pressed. */
ProgressCallback progressPrinter ();

/** ".ply", ".stl", ".obj", ".vtk". */
std::vector<std::string> meshExtensions ();

// The three below are instantiated for pcl::PointXYZ and pcl::PointNormal (a cloud read with its normals).

/** Prints the sampling / training / meshing timings and the mesh's topology; returns the topology. With
  * `sweep_blur_given` (the user set -grid_sweep_blur) it warns when the input has no sweep direction to blur along. */
template <typename PointT>
MeshTopology reportReconstruction (const pcl::NeuralImplicitSurface<PointT> &nis, const pcl::PolygonMesh &mesh,
                                   bool sweep_blur_given = false);
/** Adds "timings", "final_losses" and "counts" of a reconstruction to `j`. */
template <typename PointT>
void addReconstructionJson (Json &j, const pcl::NeuralImplicitSurface<PointT> &nis, const MeshTopology &topo,
                            const PhaseTimer &timer);

} // namespace cli
} // namespace pcl_neural_sdf
