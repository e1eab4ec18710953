// Internal: the grid learner (FieldType::Grid, preset "grid"). Plain C++ (no LibTorch): the pull loss and SCC of
// The pull loss and SCC with hand-written derivatives on trilinear SDF values, sparse Adam on the nodes a batch touches.
#pragma once

#include "mesh/large_buffer.h"

#include <pcl_neural_sdf/mesh/point_matrix.h>
#include <pcl_neural_sdf/sdf/sdf_options.h>
#include <pcl_neural_sdf/sdf/sdf_trainer.h>

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
/** SDF values (normalised units) at the nodes of a regular grid: node (i, j, k) lies at origin + cell·(i, j, k) and
  * holds values[(k·ny + j)·nx + i]. */
struct SdfGrid
{
  std::array<int, 3> dims{{0, 0, 0}};
  Eigen::Vector3d origin = Eigen::Vector3d::Zero ();
  double cell = 0;
  std::vector<float> values;

  SdfGrid () = default;
  /** Copies hold their values in huge pages (mesh/large_buffer.h): a warm start copies a box-sized grid per blur. */
  SdfGrid (const SdfGrid &o) : dims (o.dims), origin (o.origin), cell (o.cell), values (largeCopy (o.values)) {}
  SdfGrid &operator= (const SdfGrid &o)
  {
    if (this != &o)
    {
      dims = o.dims;
      origin = o.origin;
      cell = o.cell;
      values = largeCopy (o.values);
    }
    return *this;
  }
  SdfGrid (SdfGrid &&) = default;
  SdfGrid &operator= (SdfGrid &&) = default;

  std::size_t nodes () const { return std::size_t (dims[0]) * dims[1] * dims[2]; }
  std::size_t index (int i, int j, int k) const { return (std::size_t (k) * dims[1] + j) * dims[0] + i; }
  /** Trilinear value at p (normalised); clamped to the grid, plus the distance to the grid's box outside it. The
    * gradient (optional) is that of the trilinear interpolant. */
  float sample (const float *p, float *gradient = nullptr) const;
  /** sample (p) without the gradient, inline: the warm start's checks take 10⁸ of them on a large lattice. The same
    * operations in the same order, so the same float. */
  float value (const float *p) const
  {
    double x[3];
    for (int a = 0; a < 3; ++a)
      x[a] = (double (p[a]) - origin[a]) / cell;
    return valueAtCell (x);
  }
  /** The same at x in cell units (node (i, j, k) at x = (i, j, k)): the blur along the sweep steps through cells
    * (no division a coordinate, no rounding of its positions to floats). */
  float valueAtCell (const double x[3]) const
  {
    int ijk[3];
    float u[3], outside[3];
    for (int a = 0; a < 3; ++a)
    {
      const double xc = std::clamp (x[a], 0.0, double (dims[a] - 1));
      ijk[a] = std::min (int (xc), dims[a] - 2);
      u[a] = float (xc - ijk[a]);
      outside[a] = float ((x[a] - xc) * cell);
    }
    const float *c = values.data () + index (ijk[0], ijk[1], ijk[2]);
    const std::size_t dy = std::size_t (dims[0]), dz = std::size_t (dims[0]) * dims[1];
    const float v[8] = {c[0], c[1], c[dy], c[dy + 1], c[dz], c[dz + 1], c[dz + dy], c[dz + dy + 1]};
    float s = 0;
    for (int k = 0; k < 8; ++k)
    {
      const float wx = (k & 1) ? u[0] : 1.f - u[0], wy = ((k >> 1) & 1) ? u[1] : 1.f - u[1], wz = (k >> 2) ? u[2] : 1.f - u[2];
      s += wx * wy * wz * v[k];
    }
    if (outside[0] == 0 && outside[1] == 0 && outside[2] == 0)
      return s;  // s + √0: s is never −0 (a sum from +0)
    return s + std::sqrt (outside[0] * outside[0] + outside[1] * outside[1] + outside[2] * outside[2]);
  }
};

/** One query's loss: pull ‖q − s·n − t‖ (or its square) + λ_scc·(1 − cos(∇s, q′ − t)), with s and ∇s trilinear in
  * the 8 corner values c of its cell (corner = dx + 2·dy + 4·dz; u = local coordinates in [0, 1]³, h = cell).
  * Adds scale · ∂loss/∂c to dc; returns false (and adds nothing) where ∇s vanishes. */
bool queryLossGradient (const float c[8], const float u[3], float h, const float q[3], const float t[3], bool squared,
                        double lambda_scc, float scale, float dc[8], double &pull, double &scc);

/** The learner. train () works in normalised coordinates (the caller normalises). */
class GridPull
{
public:
  explicit GridPull (const SdfOptions &options) : options_ (options) {}

  /** The warm start: nodes within 0.9 point spacing (or cell) of a point are occupied; what the box border reaches
    * through unoccupied nodes is outside, the rest inside (a volumetric cloud's solid, a surface cloud's enclosed
    * space); the signed distance to that interface (negative inside), blurred by grid_init_blur. `boundary`, when
    * given, gets the points next to the outside: the surface the pull loss aims at (a volumetric cloud's interior
    * tells a grid nothing about the surface; the network's warm start needs only the grid and passes none). Throws
    * std::invalid_argument when the grid would exceed 2^28 nodes. */
  SdfGrid initialGrid (const PointMatrix &points, PointMatrix *boundary = nullptr, TrainingReport *report = nullptr,
                       const PointMatrix *normals = nullptr) const;

  /** Warm start (from `normals`' tangent planes where given, unless the cloud is read as volumetric), query sampling
    * around the boundary points, then the schedule of options.schedule.iterations steps. */
  SdfGrid train (const PointMatrix &points, TrainingReport &report, const ProgressCallback &callback,
                 int callback_interval, const PointMatrix *normals = nullptr) const;

private:
  SdfOptions options_;
};

/** Pieces and Euler characteristic (V − F/2 of the closed, welded marching-cubes surface) of a grid's zero level at its
  * nodes; genus = pieces − χ/2. */
struct SurfaceTopology
{
  std::size_t pieces = 0;
  long euler = 0;
  long genus () const { return long (pieces) - euler / 2; }
  bool operator== (const SurfaceTopology &o) const { return pieces == o.pieces && euler == o.euler; }
};
SurfaceTopology zeroLevelTopology (const SdfGrid &g);

} // namespace detail
} // namespace pcl_neural_sdf
