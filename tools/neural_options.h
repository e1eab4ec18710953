// Options shared by the tools that run the neural reconstruction (pcl_neural_surface, pcl_us_reconstruct).
#pragma once

#include "tool_common.h"

#include <pcl_neural_sdf/sdf/neural_sdf_options.h>
#include <pcl_neural_sdf/sdf/neural_sdf_trainer.h>
#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/surface/neural_implicit_surface.h>

#include <sstream>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
namespace tools
{
struct OptionDoc
{
  std::string name;
  bool takes_value;
  std::string default_value;
  std::string help;
};

/** The learner's and mesher's options with their defaults. */
std::vector<OptionDoc> neuralOptionDocs ();
/** A number as the help prints defaults (shortest form: 0.005, 15000). */
std::string num (double v);
/** "-h", "-v", "-json", "-progress": options every tool has. */
std::vector<OptionDoc> commonOptionDocs ();
void printOptions (const std::vector<OptionDoc> &docs);
/** Throws ToolError on an argument starting with '-' that no doc names. */
void rejectUnknown (int argc, char **argv, const std::vector<OptionDoc> &docs);
/** Arguments that are neither options nor option values. */
std::vector<std::string> positionalArguments (int argc, char **argv, const std::vector<OptionDoc> &docs);

/** Every occurrence is checked; the last one wins (as when a script appends an override). */
template <typename T>
void
parseValue (int argc, char **argv, const std::string &name, T &value)
{
  for (int idx = 1; idx < argc; ++idx)
  {
    if (argv[idx] != name)
      continue;
    if (idx + 1 >= argc)
      throw ToolError ("option " + name + " needs a value");
    std::istringstream s (argv[idx + 1]);
    T v;
    if (!(s >> v) || !s.eof ())
      throw ToolError ("option " + name + ": cannot parse '" + argv[idx + 1] + "'");
    value = v;
  }
}
/** Strings are taken whole (titles may hold spaces). */
template <>
inline void
parseValue<std::string> (int argc, char **argv, const std::string &name, std::string &value)
{
  for (int idx = 1; idx < argc; ++idx)
  {
    if (argv[idx] != name)
      continue;
    if (idx + 1 >= argc)
      throw ToolError ("option " + name + " needs a value");
    value = argv[idx + 1];
  }
}
bool hasSwitch (int argc, char **argv, const std::string &name);

/** The preset named by -preset (default `default_preset`; "auto" resolved for -device, the name written to
  * `resolved_preset`), then every flag of neuralOptionDocs(). */
NeuralSdfOptions parseNeuralOptions (int argc, char **argv, const std::string &default_preset = "auto",
                                     std::string *resolved_preset = nullptr);
Json settingsJson (const NeuralSdfOptions &o, const std::string &preset);
/** A progress line (iteration, losses, lr, ETA) on stderr; returns false once Ctrl-C was pressed. */
ProgressCallback progressPrinter ();

/** ".ply", ".stl", ".obj", ".vtk". */
std::vector<std::string> meshExtensions ();

/** Prints the sampling / training / meshing timings and the mesh's topology; returns the topology. */
MeshTopology reportReconstruction (const pcl::NeuralImplicitSurface<pcl::PointXYZ> &nis, const pcl::PolygonMesh &mesh);
/** Adds "timings", "final_losses" and "counts" of a reconstruction to `j`. */
void addReconstructionJson (Json &j, const pcl::NeuralImplicitSurface<pcl::PointXYZ> &nis, const MeshTopology &topo,
                            const PhaseTimer &timer);

} // namespace tools
} // namespace pcl_neural_sdf
