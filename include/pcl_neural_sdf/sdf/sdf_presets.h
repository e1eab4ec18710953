/*
 * pcl_neural_sdf — neural implicit surface reconstruction for freehand 3D ultrasound.
 * BSD-3-Clause.
 */
#pragma once

#include <pcl_neural_sdf/sdf/sdf_options.h>

#include <optional>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** The learner's named settings, and the one place that says what "auto" — the default of NeuralImplicitSurface,
  * FreehandReconstructionOptions and the tools — runs, and what it falls back to.
  *
  *  - auto: on a CPU the grid field ("grid"), and where the cloud encloses no volume at its spacing (the grid has no
  *    warm start: an open patch, a shell with holes) the small network ("small_network"); on CUDA the reference
  *    ("funsr"), with no fallback. The grid on a CPU because it is more accurate than the small network on the
  *    simulated sweeps, keeps their topology, and trains in seconds (docs/benchmarks.md, "Freehand sweeps").
  *  - grid: the pull loss and SCC on trilinear SDF values at the nodes of a grid of the cloud's spacing,
  *    warm-started from the cloud's occupancy; no network, no LibTorch in training (SdfOptions{}).
  *  - small_network: the pull loss and SCC on a 4×128 network, 800 steps, random downsampling; OSC-ADL off.
  *  - funsr: the reference code's settings (8×256 network, 15000 steps, all three terms).
  *  - paper: the paper's text where it differs from the code (squared pull, ½ factors, λ = 0.01, 20000 steps).
  *  - neural_pull, scc_only, adl_only: the reference with only the pull loss, with SCC only, with OSC-ADL only. */
class SdfPresets
{
public:
  /** A preset's name and one line saying what it is. */
  struct Entry
  {
    std::string name;
    std::string summary;
  };
  /** Every preset, "auto" first, in the order help lists them. */
  static const std::vector<Entry> &entries ();
  static std::vector<std::string> names ();

  /** The preset "auto" stands for on `device` ("grid" on a CPU, "funsr" on CUDA); any other known name itself.
    * Throws std::invalid_argument on an unknown name, listing the known ones. */
  static std::string resolve (const std::string &name, const std::string &device = "cpu");
  /** The settings of a preset ("auto" resolved for `device`), with `device` set. Throws std::invalid_argument on an
    * unknown name. */
  static SdfOptions get (const std::string &name, const std::string &device = "cpu");
  /** The preset `name` falls back to where the grid field cannot be built (a cloud that encloses no volume at its
    * spacing): "small_network" for "auto" on a CPU, "" (none: an error) otherwise. */
  static std::string fallback (const std::string &name, const std::string &device = "cpu");
  /** get (fallback (name, device)), or none. */
  static std::optional<SdfOptions> fallbackOptions (const std::string &name, const std::string &device = "cpu");
};

} // namespace pcl_neural_sdf
