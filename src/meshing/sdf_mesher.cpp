#include <pcl_neural_sdf/meshing/sdf_mesher.h>

#include <pcl_neural_sdf/mesh/components.h>

#include "mesh/grid_flood.h"
#include "mesh/marching_cubes.h"

#include <array>
#include <chrono>
#include <cstdint>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace pcl_neural_sdf
{
namespace
{
using Clock = std::chrono::steady_clock;

struct Grid
{
  std::int64_t n[3];
  double h;
  Eigen::Vector3d origin;
  std::int64_t index (std::int64_t i, std::int64_t j, std::int64_t k) const { return i + n[0] * (j + n[1] * k); }
  std::int64_t size () const { return n[0] * n[1] * n[2]; }
};

/** Evaluates the nodes listed in `nodes` and writes them into `values`. */
void
evaluateNodes (const SdfMesher::BatchEvaluator &field, const Grid &g, const std::vector<std::int64_t> &nodes,
               std::vector<float> &values)
{
  constexpr std::size_t kBatch = 1 << 16;
  std::vector<float> xyz, out;
  for (std::size_t start = 0; start < nodes.size (); start += kBatch)
  {
    const std::size_t m = std::min (kBatch, nodes.size () - start);
    xyz.resize (3 * m);
    out.resize (m);
    for (std::size_t r = 0; r < m; ++r)
    {
      const std::int64_t id = nodes[start + r];
      const std::int64_t i = id % g.n[0], j = (id / g.n[0]) % g.n[1], k = id / (g.n[0] * g.n[1]);
      xyz[3 * r + 0] = static_cast<float> (g.origin.x () + i * g.h);
      xyz[3 * r + 1] = static_cast<float> (g.origin.y () + j * g.h);
      xyz[3 * r + 2] = static_cast<float> (g.origin.z () + k * g.h);
    }
    field (xyz.data (), m, out.data ());
    for (std::size_t r = 0; r < m; ++r)
    {
      if (!std::isfinite (out[r]))
        throw std::runtime_error ("the field returned a non-finite value during meshing");
      values[nodes[start + r]] = out[r];
    }
  }
}
/** Fills the field's cavities: nodes outside (value > iso) that the box border cannot reach through outside nodes
  * (6-connected: two such nodes are never separated by the surface) each enclose an inward-facing closed shell.
  * Their values are reflected through the iso-level (inside, at the same distance, so the cells they share with the
  * outer surface keep its shape). Returns the number of pockets; `filled` gets their nodes. */
std::size_t
fillCavities (const Grid &g, float iso, std::vector<float> &values, std::size_t &filled)
{
  const std::array<std::int64_t, 3> dims{{g.n[0], g.n[1], g.n[2]}};
  const auto outside = [&] (std::int64_t node) { return values[node] > iso; };
  std::vector<unsigned char> reached = detail::floodFromBorder (dims, outside);  // 1: reached from the border
  std::vector<std::int64_t> stack;
  constexpr unsigned char kPocket = 2;
  std::size_t pockets = 0;
  for (std::size_t id = 0; id < values.size (); ++id)
    if (!reached[id] && outside (std::int64_t (id)))
    {
      ++pockets;
      reached[id] = kPocket;
      stack.push_back (std::int64_t (id));
      detail::floodFill (dims, stack, reached, outside, kPocket);
    }
  filled = 0;
  for (std::size_t id = 0; id < values.size (); ++id)
    if (reached[id] == kPocket)
    {
      values[id] = 2.f * iso - values[id];
      ++filled;
    }
  return pockets;
}
/** The sampling grid over the box: cells of the largest extent / resolution, node counts rounded up to multiples of
  * the coarsest stride s0 (plus one), centred on the box. */
Grid
meshingGrid (const Eigen::Vector3d &box_min, const Eigen::Vector3d &extent, int resolution, std::int64_t s0)
{
  Grid g;
  g.h = extent.maxCoeff () / resolution;
  for (int a = 0; a < 3; ++a)
  {
    const std::int64_t cells = std::max<std::int64_t> (1, std::int64_t (std::ceil (extent[a] / g.h - 1e-9)));
    g.n[a] = ((cells + s0 - 1) / s0) * s0 + 1;
    // Centre the (slightly larger) grid on the box.
    g.origin[a] = box_min[a] - 0.5 * ((g.n[a] - 1) * g.h - extent[a]);
  }
  return g;
}

/** Marks the half-stride nodes of every stride-s cell that may hold the surface: a sign change at its corners, or a
  * corner within `band` of the iso-level. */
void
markCellsNearSurface (const Grid &g, const std::vector<float> &values, std::int64_t s, float iso, float band,
                      std::vector<std::uint8_t> &refine)
{
  const std::int64_t hs = s / 2;
  refine.assign (g.size (), 0);
  for (std::int64_t k = 0; k + s < g.n[2]; k += s)
    for (std::int64_t j = 0; j + s < g.n[1]; j += s)
      for (std::int64_t i = 0; i + s < g.n[0]; i += s)
      {
        bool pos = false, neg = false, near = false;
        for (int c = 0; c < 8; ++c)
        {
          const float v = values[g.index (i + (c & 1) * s, j + ((c >> 1) & 1) * s, k + ((c >> 2) & 1) * s)] - iso;
          pos |= v > 0;
          neg |= v <= 0;
          near |= std::fabs (v) < band;
        }
        if (!(near || (pos && neg)))
          continue;
        for (std::int64_t dk = 0; dk <= s; dk += hs)
          for (std::int64_t dj = 0; dj <= s; dj += hs)
            for (std::int64_t di = 0; di <= s; di += hs)
              refine[g.index (i + di, j + dj, k + dk)] = 1;
      }
}

/** The half-stride nodes new at stride s: the marked ones go to `nodes` (to be evaluated), the others are
  * interpolated from their stride-s cell (trilinear, weights 0, ½, 1). */
void
interpolateUnmarked (const Grid &g, std::int64_t s, const std::vector<std::uint8_t> &refine, std::vector<float> &values,
                     std::vector<std::int64_t> &nodes)
{
  const std::int64_t hs = s / 2;
  nodes.clear ();
  for (std::int64_t k = 0; k < g.n[2]; k += hs)
    for (std::int64_t j = 0; j < g.n[1]; j += hs)
      for (std::int64_t i = 0; i < g.n[0]; i += hs)
      {
        if (i % s == 0 && j % s == 0 && k % s == 0)
          continue;
        const std::int64_t id = g.index (i, j, k);
        if (refine[id])
        {
          nodes.push_back (id);
          continue;
        }
        const std::int64_t i0 = i - i % s, j0 = j - j % s, k0 = k - k % s;
        const std::int64_t i1 = (i % s) ? i0 + s : i0, j1 = (j % s) ? j0 + s : j0, k1 = (k % s) ? k0 + s : k0;
        values[id] = 0.125f * (values[g.index (i0, j0, k0)] + values[g.index (i1, j0, k0)] +
                               values[g.index (i0, j1, k0)] + values[g.index (i1, j1, k0)] +
                               values[g.index (i0, j0, k1)] + values[g.index (i1, j0, k1)] +
                               values[g.index (i0, j1, k1)] + values[g.index (i1, j1, k1)]);
      }
}

/** Values exactly at the iso-level make marching cubes emit coincident vertices and pinched (non-manifold)
  * triangles: they are nudged outward. With `close_at_boundary` the border is outside, so every surface closes. */
void
prepareForMarchingCubes (const Grid &g, float iso, bool close_at_boundary, std::vector<float> &values)
{
  const float nudge = std::max (1e-7f, std::fabs (iso) * 1e-6f);
  for (auto &v : values)
    if (v == iso)
      v = iso + nudge;
  if (!close_at_boundary)
    return;
  const float outside = iso + static_cast<float> (0.5 * g.h);
  for (std::int64_t k = 0; k < g.n[2]; ++k)
    for (std::int64_t j = 0; j < g.n[1]; ++j)
      for (std::int64_t i = 0; i < g.n[0]; ++i)
        if (i == 0 || j == 0 || k == 0 || i == g.n[0] - 1 || j == g.n[1] - 1 || k == g.n[2] - 1)
        {
          float &v = values[g.index (i, j, k)];
          v = std::max (v, outside);
        }
}
} // namespace

void
SdfMesher::extract (const BatchEvaluator &field, const Eigen::Vector3d &box_min, const Eigen::Vector3d &box_max,
                    pcl::PolygonMesh &mesh, Report *report) const
{
  if (resolution_ < 2)
    throw std::invalid_argument ("meshing resolution must be >= 2");
  const Eigen::Vector3d extent = box_max - box_min;
  if (!(extent.minCoeff () >= 0) || !(extent.maxCoeff () > 0) || !extent.allFinite ())
    throw std::invalid_argument ("meshing box is empty or not finite");

  Report rep;
  // Coarsest stride: 2^levels with about 16 cells along the largest extent at the coarsest level.
  int levels = 0;
  while (!dense_ && (resolution_ >> (levels + 1)) >= 16)
    ++levels;
  const std::int64_t s0 = std::int64_t (1) << levels;

  const Grid g = meshingGrid (box_min, extent, resolution_, s0);
  for (int a = 0; a < 3; ++a)
    rep.dims[a] = static_cast<int> (g.n[a]);
  rep.voxel_size = g.h;

  const auto t_eval = Clock::now ();
  std::vector<float> values (g.size (), 0.f);
  std::vector<std::int64_t> nodes;
  // Level 0: every node on the coarse lattice.
  for (std::int64_t k = 0; k < g.n[2]; k += s0)
    for (std::int64_t j = 0; j < g.n[1]; j += s0)
      for (std::int64_t i = 0; i < g.n[0]; i += s0)
        nodes.push_back (g.index (i, j, k));
  evaluateNodes (field, g, nodes, values);
  rep.evaluations_per_level.push_back (nodes.size ());

  const float iso = static_cast<float> (iso_);
  std::vector<std::uint8_t> refine;
  for (std::int64_t s = s0; s >= 2; s /= 2)
  {
    const float band = static_cast<float> (band_factor_ * std::sqrt (3.0) * s * g.h);
    markCellsNearSurface (g, values, s, iso, band, refine);
    interpolateUnmarked (g, s, refine, values, nodes);
    evaluateNodes (field, g, nodes, values);
    rep.evaluations_per_level.push_back (nodes.size ());
  }
  for (auto c : rep.evaluations_per_level)
    rep.evaluations += c;

  prepareForMarchingCubes (g, iso, close_at_boundary_, values);
  if (fill_cavities_)
    rep.cavities_filled = fillCavities (g, iso, values, rep.cavity_nodes);
  rep.evaluation_s = std::chrono::duration<double> (Clock::now () - t_eval).count ();

  const auto t_mc = Clock::now ();
  const int dims[3] = {static_cast<int> (g.n[0]), static_cast<int> (g.n[1]), static_cast<int> (g.n[2])};
  marchingCubes (values, dims, g.origin, g.h, iso_, out_scale_, out_offset_, mesh);
  if (min_piece_volume_ > 0)
    rep.pieces_removed = removeSmallComponents (mesh, min_piece_volume_, &rep.piece_faces_removed);
  rep.marching_s = std::chrono::duration<double> (Clock::now () - t_mc).count ();
  if (report)
    *report = rep;
}

} // namespace pcl_neural_sdf
