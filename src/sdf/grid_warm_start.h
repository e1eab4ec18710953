// Internal: the grid learner's warm start, in named steps — the lattice over the cloud, the occupancy, its closing,
// the inside (what the box border does not reach), the signed distance, the blurs, the choice of closing and blur by
// the start's topology, the check that the cloud encloses a volume, and the boundary points the pull loss aims at.
#pragma once

#include "sdf/grid_pull.h"

#include <pcl_neural_sdf/mesh/point_matrix.h>
#include <pcl_neural_sdf/sdf/sdf_options.h>
#include <pcl_neural_sdf/sdf/sdf_trainer.h>

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
/** Separable Gaussian blur of a grid's values (σ in cells, edges clamped), in place, on `threads` (0 = all cores). */
void blurValues (SdfGrid &g, double sigma, int threads = 0);

/** The warm start's smoothing of a signed distance through its blurred occupancy (see docs/changelog.md, "Blurring
  * the occupancy"), in place. */
void blurThroughOccupancy (SdfGrid &g, double sigma, int threads = 0);

/** A Gaussian of σ cells along the part of direction d tangent to the level sets, near the zero level, in place. */
void blurAlongTangent (SdfGrid &g, const Eigen::Vector3d &d, double sigma, int threads);

/** Lattices of at least this many nodes (2^24 unless set) keep the larger closing's inside instead of its start while
  * the smaller closing is built, and build that start again where it is taken. Returns the previous value (tests set
  * it to 0 to check that the start built again is the same). */
std::size_t setLargeLatticeNodes (std::size_t nodes);

/** The warm start of one cloud (normalised coordinates) under one set of options. */
class GridWarmStart
{
public:
  /** Measures the point spacing and lays the lattice: a whole number of cells of grid_cell spacings, the padding
    * around the cloud. Throws std::invalid_argument (fewer than 2 points, all coinciding, more than 2^28 nodes)
    * and std::runtime_error (above the memory limit) before allocating. */
  GridWarmStart (const PointMatrix &points, const SdfOptions &options);

  /** Nodes within `radius` (normalised units) of a point. */
  std::vector<unsigned char> occupancy (double radius) const;
  /** The occupancy within `radius` and the nodes the box border does not reach through unoccupied nodes
    * (6-connected); `inside` is empty when there are none (or all are). */
  struct Enclosure
  {
    double radius = -1;
    std::vector<unsigned char> occupied, inside;
  };
  /** The enclosure at `radius`, computed once for the last radius asked (the solid start, the cavity test and the
    * surface start all begin at the closing's radius). */
  const Enclosure &enclosureAt (double radius) const;
  /** The signed distance (negative inside) to the interface half a cell outside the inside nodes, plus `offset`. */
  SdfGrid signedDistance (const std::vector<unsigned char> &inside, double offset) const;
  /** Blurs a start by `blur_cells` as the options say (the distance or the occupancy; more along the sweep). */
  void blurStart (SdfGrid &s, double blur_cells) const;
  /** The signed distance closed by `close_spacings` point spacings: occupancy within r0 + close, inside, signed
    * distance moved inward by the closing. Throws EnclosesNoVolume where nothing is enclosed. Without
    * `keep_enclosure` the enclosure is not kept for later calls, and its occupancy is freed before the distance. */
  SdfGrid closedDistance (double close_spacings, bool keep_enclosure = true) const;
  /** The start at grid_close and grid_init_blur, or at the smaller closing (grid_close_min) where that gives the same
    * surface topology, or at the smaller blur (grid_blur_min) where both closings agree on a topology the larger
    * blur changed. What was chosen and why goes into `report`. With `widest_holds_points`, first
    * requirePointsInside of the start that holds the most points of all it may take (the larger closing, the smaller
    * blur). */
  SdfGrid chosenStart (TrainingReport *report, bool widest_holds_points = false) const;
  /** The share of the nodes the volumetric start's occupancy (closed by grid_close) encloses that are empty: about 0
    * for points filling a solid (the closing fills its small holes), large for points on a closed surface. */
  double cavityFraction () const;
  /** A surface cloud's start: for the smallest shell radius tried (r0 + grid_close, then 4, 6, 9 point spacings)
    * whose occupancy encloses an empty cavity, the signed distance to the shell's mid-surface (the nodes nearer the
    * cavity than the outside are inside), blurred by grid_init_blur, the points' median distance to its zero
    * level at most half the shell's radius. Throws EnclosesNoVolume when no radius gives one (an open scan). */
  SdfGrid surfaceStart (TrainingReport *report) const;
  /** An oriented cloud's start: at every node the signed distance to the tangent plane of its nearest point,
    * n·(x − p), blurred by grid_init_blur. The sign comes from the normals (unit, one per point, pointing out of the
    * object), so it needs no inside: an open scan (one view, a wall) gets one as a closed one does. */
  SdfGrid orientedStart (const PointMatrix &normals, TrainingReport *report) const;
  /** A scan (points on a surface, not on a lattice) read as a solid: the closing's solid holds its points, so its
    * zero level runs along their outer side. Moves the level through the points' median (every point a pull target,
    * the reading "surface"), as a closed shell's mid-surface start has it. */
  void levelThroughPoints (SdfGrid &start, PointMatrix *boundary, TrainingReport *report) const;
  /** The share of the points within the pull targets' band (grid_target_band cells) of a start's zero level. */
  double shareNearSurface (const SdfGrid &start) const;
  /** Throws EnclosesNoVolume when fewer than 10 % of the points lie inside the start (a surface with holes). */
  void requirePointsInside (const SdfGrid &start) const;
  /** Whether the points lie on a lattice (at least half their nearest-neighbour distances within 1 % of the median):
    * the centres of voxels, a volumetric cloud, not samples of a surface. */
  bool onLattice () const { return on_lattice_; }
  /** The points next to the outside (a node within rb that no point is near) and within grid_target_band cells of
    * the start's zero level: the surface the pull loss aims at. With `every_point` (a surface cloud: all its points
    * are on the surface) the band alone decides. */
  PointMatrix pullTargets (const SdfGrid &start, bool every_point = false) const;

  double spacing () const { return spacing_; }
  const SdfGrid &lattice () const { return lattice_; }

private:
  /** A surface reading's report: its kind, the shell's radius (point spacings; 0 = none), no closing, the blur. */
  void reportReading (TrainingReport *report, const char *kind, double shell_radius) const;
  /** Calls fn (node) for the nodes within `radius` of p until it returns true; returns whether it did. */
  template <typename Fn>
  bool forNodesNear (const float *p, double radius, Fn &&fn) const;

  const PointMatrix &points_;
  const SdfOptions &options_;
  double spacing_ = 0;
  SdfGrid lattice_;  ///< dims, origin, cell; no values
  double r0_ = 0, rb_ = 0;
  bool on_lattice_ = false;
  mutable Enclosure enclosure_;  ///< the last one computed
};

} // namespace detail
} // namespace pcl_neural_sdf
