#include "sdf/grid_warm_start.h"

#include "mesh/distance_transform.h"
#include "mesh/grid_flood.h"
#include "mesh/marching_cubes.h"
#include "mesh/point_bins.h"

#include <pcl_neural_sdf/filters/oriented_normals.h>
#include <pcl_neural_sdf/mesh/components.h>

#include <pcl_neural_sdf/mesh/memory_limit.h>
#include <pcl_neural_sdf/mesh/triangle_mesh.h>
#include <pcl_neural_sdf/sdf/query_sampling.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <omp.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <stdexcept>
#include <string>
#include <utility>

namespace pcl_neural_sdf
{
namespace detail
{
namespace
{
constexpr std::size_t kMaxNodes = std::size_t (1) << 28;
std::size_t large_lattice_nodes = std::size_t (1) << 24;

/** A normalised Gaussian of σ cells sampled at −⌈3σ⌉ … ⌈3σ⌉ cells. */
std::vector<float>
gaussianWeights (double sigma)
{
  const int r = int (std::ceil (3 * sigma));
  std::vector<float> w (2 * r + 1);
  float sum = 0;
  for (int i = -r; i <= r; ++i)
    sum += w[i + r] = float (std::exp (-0.5 * i * i / (sigma * sigma)));
  for (auto &x : w)
    x /= sum;
  return w;
}

/** The median of non-empty `values` (the upper one of an even count), in O(n). */
float
medianOf (std::vector<float> values)
{
  std::nth_element (values.begin (), values.begin () + std::ptrdiff_t (values.size () / 2), values.end ());
  return values[values.size () / 2];
}
} // namespace

std::size_t
setLargeLatticeNodes (std::size_t nodes)
{
  std::swap (nodes, large_lattice_nodes);
  return nodes;
}

/** Separable Gaussian blur (σ in cells, edges clamped), in place. */
void
blurValues (SdfGrid &g, double sigma, int threads)
{
  if (sigma <= 0)
    return;
  const std::vector<float> w = gaussianWeights (sigma);
  const int r = int (w.size () / 2);
  struct Lines
  {
    std::vector<float> padded, out;
  };
  for (int a = 0; a < 3; ++a)
  {
    const int n = g.dims[a];
    forEachLineParallel<Lines> (g.dims, a, threads, [&] (Lines &s, std::size_t start, std::size_t stride) {
      // The line with r copies of its end nodes each side (the clamped edge), and each tap added to all nodes in
      // turn: every node's sum is w[0]·x[i − r] + … + w[2r]·x[i + r] in that order, as one node at a time, and the
      // loop over the nodes vectorises.
      s.padded.resize (std::size_t (n + 2 * r));
      s.out.assign (std::size_t (n), 0.f);
      for (int i = -r; i < n + r; ++i)
        s.padded[std::size_t (i + r)] = g.values[start + std::size_t (std::clamp (i, 0, n - 1)) * stride];
      float *out = s.out.data ();
      for (int o = 0; o <= 2 * r; ++o)
      {
        const float wo = w[std::size_t (o)], *x = s.padded.data () + o;
        for (int i = 0; i < n; ++i)
          out[i] += wo * x[i];
      }
      for (int i = 0; i < n; ++i)
        g.values[start + i * stride] = out[i];
    });
  }
}

/** The warm start's smoothing, in place: near the surface the signed distance of the blurred occupancy,
  * (½ − G_σ * [g < 0])·σ·√(2π) (slope 1 across a flat face; it levels off at ±1.25σ), beyond 3σ the unblurred
  * distance g, blended between 2σ and 3σ (σ in cells). Blurring the distance itself raises it wherever two faces are
  * within a few σ (a plate's mid-plane by σ·√(2/π)), so thin parts thin (a 4-voxel plate's faces 0.36 voxel inward
  * each at σ = 2); the blurred occupancy moves them 0.14 (docs/changelog.md, "Blurring the occupancy"). The blend
  * keeps the field a distance far from the surface (the target band, the uniform queries). */
void
blurThroughOccupancy (SdfGrid &g, double sigma, int threads)
{
  if (sigma <= 0)
    return;
  SdfGrid occ;
  occ.dims = g.dims;
  assignLarge (occ.values, g.values.size ());
  for (std::size_t i = 0; i < g.values.size (); ++i)
    occ.values[i] = g.values[i] < 0 ? 1.f : 0.f;
  blurValues (occ, sigma, threads);
  const double kPi = 3.14159265358979323846;
  const double slope = sigma * g.cell * std::sqrt (2 * kPi), from = 2 * sigma * g.cell, to = 3 * sigma * g.cell;
  for (std::size_t i = 0; i < g.values.size (); ++i)
  {
    const double s = (0.5 - occ.values[i]) * slope, d = g.values[i];
    const double w = std::clamp ((std::fabs (d) - from) / (to - from), 0.0, 1.0);
    // Where the two disagree in sign (a blob the blur dissolved, a gap it filled), the blurred occupancy decides.
    g.values[i] = float ((s < 0) == (d < 0) ? s + w * (d - s) : s);
  }
}

/** A Gaussian of σ cells along the part of d (unit) tangent to the level sets, in place: a node within (⌈3σ⌉ + 3)
  * cells of the zero level takes the weighted mean of the trilinear values at node + k·t (in cells), k = −⌈3σ⌉ … ⌈3σ⌉,
  * t = d − (d·n)n with n the field's normal there (central differences). Tangent only, because a blur across a
  * face moves it where the face is part of something thin (a 3 mm lamina across the sweep thins), and jitter that
  * moves frames within their planes does not move a face whose normal is the sweep's (docs/changelog.md, "Blurring
  * along the sweep"). A farther node keeps its value (a mean over
  * ±⌈3σ⌉ cells cannot change its sign there; targets and queries are within 3 cells of the zero level). */
void
blurAlongTangent (SdfGrid &g, const Eigen::Vector3d &d, double sigma, int threads)
{
  if (sigma <= 0)
    return;
  const std::vector<float> w = gaussianWeights (sigma);
  const int r = int (w.size () / 2);
  const SdfGrid &src = g;
  const float reach = float ((r + 3) * g.cell);
  const Eigen::Vector3d step = d.normalized ();  // a cell along d, in cells
  // A node of plane k reads planes k − r … k + r + 1 (its taps, trilinear, and its normal's differences): plane k's new
  // values wait in a ring of r + 2 planes and go in once plane k + r is done, when nothing left reads its old ones.
  // A copy of the box or a list of the band's values (most of a thin bone's box) was a third grid at the warm start's
  // peak.
  const int nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  const std::size_t plane = std::size_t (nx) * std::size_t (ny);
  const int ring = std::min (nz, r + 2);
  std::vector<float> pending (std::size_t (ring) * plane);
  const int nt = threads > 0 ? threads : omp_get_num_procs ();
  const auto flush = [&] (int k) {
    std::copy_n (pending.data () + std::size_t (k % ring) * plane, plane, g.values.data () + std::size_t (k) * plane);
  };
  for (int k = 0; k < nz; ++k)
  {
    float *out = pending.data () + std::size_t (k % ring) * plane;
#pragma omp parallel for schedule(dynamic, 4) num_threads(nt)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
      {
        const std::size_t node = g.index (i, j, k);
        float &o = out[std::size_t (j) * nx + i];
        o = src.values[node];
        if (std::fabs (o) > reach)
          continue;
        const int ijk[3] = {i, j, k};
        Eigen::Vector3d n;
        for (int a = 0; a < 3; ++a)
        {
          int lo[3] = {i, j, k}, hi[3] = {i, j, k};
          lo[a] = std::max (0, ijk[a] - 1);
          hi[a] = std::min (g.dims[a] - 1, ijk[a] + 1);
          n[a] = src.values[g.index (hi[0], hi[1], hi[2])] - src.values[g.index (lo[0], lo[1], lo[2])];
        }
        if (n.norm () > 0)
          n.normalize ();
        const Eigen::Vector3d st = step - step.dot (n) * n;  // n = 0 (a flat spot): along d itself
        float acc = 0;
        for (int t = -r; t <= r; ++t)
        {
          const double x[3] = {i + t * st[0], j + t * st[1], k + t * st[2]};
          acc += w[t + r] * src.valueAtCell (x);
        }
        o = acc;
      }
    if (k - r - 1 >= 0)
      flush (k - r - 1);
  }
  for (int k = std::max (0, nz - r - 1); k < nz; ++k)
    flush (k);
}

SurfaceTopology
zeroLevelTopology (const SdfGrid &g)
{
  const int dims[3] = {g.dims[0], g.dims[1], g.dims[2]};
  SurfaceTopology t;
  const TriangleMesh tm = marchingCubesForCounts (g.values, dims, g.origin, g.cell, 0.0);
  if (tm.faces.empty ())
    return t;
  componentLabels (tm, t.pieces);
  t.euler = long (tm.vertices.size ()) - long (tm.faces.size ()) / 2;
  return t;
}


GridWarmStart::GridWarmStart (const PointMatrix &points, const SdfOptions &options) : points_ (points), options_ (options)
{
  const SdfOptions &o = options_;
  if (points.rows () < 2)
    throw std::invalid_argument ("the grid field needs at least 2 points");
  // The spacing and the lattice test from every point's nearest neighbour, or (a large cloud: a 240 mm bone's voxels
  // are 8 M points) from an evenly strided million of them — a median and a share, estimated to well under 0.1 % —
  // whose nearest neighbours come from bins (mesh/point_bins.h: the kd-tree's distances, 5× sooner).
  constexpr Eigen::Index kSpacingSample = Eigen::Index (1) << 20;
  float median_nn = 0;
  Eigen::VectorXf nn;
  if (points.rows () <= kSpacingSample)
    nn = kthNeighbourDistance (points, 1, o.threads, &median_nn);
  else
  {
    const Eigen::Index stride = (points.rows () + kSpacingSample - 1) / kSpacingSample;
    PointMatrix sample ((points.rows () + stride - 1) / stride, 3);
    for (Eigen::Index i = 0; i < sample.rows (); ++i)
      sample.row (i) = points.row (i * stride);
    nn = secondNearestDistances (points, sample, o.threads);
    median_nn = medianOfPositive (std::vector<float> (nn.data (), nn.data () + nn.size ()));  // as kthNeighbourDistance's
  }
#ifdef __GLIBC__
  // The free pages in the middle of the heap, left by what ran before, go back before the lattice's grids are
  // allocated: the 240 mm bone's sweep peaked 70 MB higher without this.
  malloc_trim (0);
#endif
  if (median_nn <= 0)
    throw std::invalid_argument ("the point cloud's points all coincide");
  spacing_ = median_nn;
  on_lattice_ = 2 * ((nn.array () - median_nn).abs () <= 0.01f * median_nn).count () >= nn.size ();

  SdfGrid &g = lattice_;
  g.cell = o.grid.cell * spacing_;
  const Eigen::Vector3f lo = points.colwise ().minCoeff (), hi = points.colwise ().maxCoeff ();
  // A whole number of cells, so that on a voxelised cloud (a lattice of the point spacing) the nodes are the voxel
  // centres: then the occupied nodes are the voxels and the start's interface their faces. At an arbitrary offset u
  // of the nodes against the centres (per axis, the same on all three) the 0.9-spacing occupancy below put the
  // interface up to 0.7 spacing outside the faces (u = 0.7) and 0.1 inside (u = 0.9), a per-cloud outward bias
  // (docs/changelog.md, "The grid's lattice").
  const double margin = std::ceil (o.meshing.padding * double ((hi - lo).maxCoeff ()) / g.cell + 3) * g.cell;
  double count = 1;
  for (int a = 0; a < 3; ++a)
  {
    g.origin[a] = lo[a] - margin;
    const double cells = std::ceil ((hi[a] - lo[a] + 2 * margin) / g.cell);
    count *= cells + 1;
    g.dims[a] = count <= double (kMaxNodes) ? int (cells) + 1 : 0;
  }
  if (count > double (kMaxNodes))
  {
    char nodes[32];  // llround of 1e30 nodes printed -9223372036854775808
    std::snprintf (nodes, sizeof nodes, "%.3g", count);
    throw std::invalid_argument (std::string ("the grid field would have ") + nodes +
                                 " nodes (more than 2^28): raise grid_cell (now " + std::to_string (o.grid.cell) +
                                 " point spacings)");
  }
  // At most three box-sized float grids at a time (the starts, the distance transforms; in training the field and
  // its module's copy) and the occupancy masks: a 240 mm bone's 56 M-node lattice took 0.63 GB above
  // what its warm start began with, 11 bytes a node.
  checkMemory (double (g.nodes ()) * 16, "the grid field of " + std::to_string (g.nodes ()) + " nodes",
               "raise grid_cell (now " + std::to_string (o.grid.cell) + " point spacings)");
  // Occupied: within r0 of a point (0.9 spacing covers a lattice's nodes; 0.9 cell keeps a thin shell closed).
  // rb (boundary points: a node within rb that no point is near): 1.7 cells covers every offset of a voxelised
  // cloud's lattice against the grid's nodes (half a cell on each axis needs 1.66; at 1.65 a held-out vertebra had
  // no boundary point at all).
  r0_ = 0.9 * std::max (spacing_, g.cell);
  rb_ = r0_ + 0.8 * g.cell;
}

template <typename Fn>
bool
GridWarmStart::forNodesNear (const float *p, double radius, Fn &&fn) const
{
  const SdfGrid &g = lattice_;
  int from[3], to[3];
  for (int a = 0; a < 3; ++a)
  {
    from[a] = std::max (0, int (std::ceil ((p[a] - radius - g.origin[a]) / g.cell)));
    to[a] = std::min (g.dims[a] - 1, int (std::floor ((p[a] + radius - g.origin[a]) / g.cell)));
  }
  for (int k = from[2]; k <= to[2]; ++k)
    for (int j = from[1]; j <= to[1]; ++j)
      for (int i = from[0]; i <= to[0]; ++i)
      {
        const double dx = g.origin[0] + i * g.cell - p[0], dy = g.origin[1] + j * g.cell - p[1],
                     dz = g.origin[2] + k * g.cell - p[2];
        if (dx * dx + dy * dy + dz * dz <= radius * radius && fn (g.index (i, j, k)))
          return true;
      }
  return false;
}

std::vector<unsigned char>
GridWarmStart::occupancy (double radius) const
{
  std::vector<unsigned char> occupied = largeVector<unsigned char> (lattice_.nodes (), 0);
  const int threads = options_.threads > 0 ? options_.threads : omp_get_num_procs ();
#pragma omp parallel for schedule(static) num_threads(threads)
  for (Eigen::Index p = 0; p < points_.rows (); ++p)
    forNodesNear (points_.row (p).data (), radius, [&] (std::size_t node) {
#pragma omp atomic write
      occupied[node] = 1;
      return false;
    });
  return occupied;
}

const GridWarmStart::Enclosure &
GridWarmStart::enclosureAt (double radius) const
{
  if (enclosure_.radius == radius)
    return enclosure_;
  Enclosure &e = enclosure_;
  e.radius = -1;  // until complete
  e.occupied = occupancy (radius);
  const std::array<int, 3> &d = lattice_.dims;
  const std::vector<unsigned char> outside =
      floodFromBorder ({d[0], d[1], d[2]}, [&] (std::int64_t node) { return !e.occupied[node]; });
  const std::size_t n = lattice_.nodes ();
  assignLarge<unsigned char> (e.inside, n, 0);
  std::size_t inside_count = 0;
  for (std::size_t i = 0; i < n; ++i)
    inside_count += e.inside[i] = !outside[i];
  if (inside_count == 0 || inside_count == n)
    e.inside.clear ();
  e.radius = radius;
  return e;
}

SdfGrid
GridWarmStart::signedDistance (const std::vector<unsigned char> &inside, double offset) const
{
  const std::ptrdiff_t n = std::ptrdiff_t (lattice_.nodes ());
  const int threads = options_.threads > 0 ? options_.threads : omp_get_num_procs ();
  const double cell = lattice_.cell;
  // The outside nodes' values are written over their distances to the inside, in place: two box-sized grids at a
  // time, not three.
  SdfGrid s = lattice_;
  s.values = squaredDistanceTransform (inside, lattice_.dims, threads);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::ptrdiff_t i = 0; i < n; ++i)
    if (!inside[i])
      s.values[i] = float (cell * (std::sqrt (s.values[i]) - 0.5) + offset);
  const std::vector<float> to_outside = squaredDistanceTransform (inside, lattice_.dims, threads, true);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::ptrdiff_t i = 0; i < n; ++i)
    if (inside[i])
      s.values[i] = float (cell * -(std::sqrt (to_outside[i]) - 0.5) + offset);
  return s;
}

void
GridWarmStart::blurStart (SdfGrid &s, double blur_cells) const
{
  const SdfOptions &o = options_;
  if (o.grid.blur_occupancy)
    blurThroughOccupancy (s, blur_cells, o.threads);
  else
    blurValues (s, blur_cells, o.threads);
  // More blur along the sweep, the same Gaussian in all: along it the variances add (σ² + σ_extra² = (fσ)²).
  const Eigen::Vector3d along (o.grid.sweep_direction[0], o.grid.sweep_direction[1], o.grid.sweep_direction[2]);
  if (o.grid.sweep_blur > 1 && along.norm () > 0)
    blurAlongTangent (s, along, blur_cells * std::sqrt (o.grid.sweep_blur * o.grid.sweep_blur - 1), o.threads);
}

SdfGrid
GridWarmStart::closedDistance (double close_spacings, bool keep_enclosure) const
{
  // A closing of radius R: occupy within r0 + R, then move the signed distance of that set inward by R.
  const double close = close_spacings * spacing_;
  const Enclosure &e = enclosureAt (r0_ + close);
  if (e.inside.empty ())
    throw EnclosesNoVolume ("the point cloud encloses no volume at the grid's spacing (a surface cloud with holes?): "
                            "use a network preset (small_network, funsr) or a larger grid_cell");
  if (keep_enclosure)
    return signedDistance (e.inside, close);
  const std::vector<unsigned char> inside = std::move (enclosure_.inside);
  enclosure_ = Enclosure ();
  return signedDistance (inside, close);
}

SdfGrid
GridWarmStart::chosenStart (TrainingReport *report, bool widest_holds_points) const
{
  const GridOptions &o = options_.grid;
  const bool try_close_min = o.close_min >= 0 && o.close_min < o.close;
  // The smaller blur is tried where both closings' starts at it agree on a topology the larger blur changed (a thin
  // arch cut); a noise tunnel is filled by the larger closing, so the two disagree there and the chosen start stays.
  const bool try_blur_min = try_close_min && o.blur_min >= 0 && o.blur_min < o.init_blur;
  const bool widest_is_blur_min = o.blur_min >= 0 && o.blur_min < o.init_blur;
  // Each closing's distance transforms once, each blur from a copy of it: the transforms are most of the cost. Each
  // start's topology is taken as soon as it is built and a start no longer a candidate is freed at once: at most
  // three box-sized grids at a time (a 240 mm bone's are 224 MB each).
  SdfGrid g = closedDistance (o.close);
  SurfaceTopology big_small_blur_t;
  if (try_blur_min || (widest_holds_points && widest_is_blur_min))
  {
    SdfGrid s = g;
    blurStart (s, o.blur_min);
    // The start that holds the most points of all this may take (the larger closing, the smaller blur): where even
    // it leaves the points outside, every other does — an open or leaky shell is refused before the rest is built.
    if (widest_holds_points)
      requirePointsInside (s);
    if (try_blur_min)
      big_small_blur_t = zeroLevelTopology (s);
  }
  blurStart (g, o.init_blur);
  if (widest_holds_points && !widest_is_blur_min)
    requirePointsInside (g);
  if (report)
  {
    report->grid_close_used = o.close;
    report->grid_blur_used = o.init_blur;
  }
  if (!try_close_min)
    return g;
  const SurfaceTopology big_t = zeroLevelTopology (g);
  // A large lattice (10⁸ nodes: 0.4 GB a grid) keeps the larger closing's inside, not its start, while the smaller
  // closing is built, and builds that start again where it is taken: the same grid, one grid less at the peak.
  std::vector<unsigned char> big_inside;
  if (lattice_.nodes () >= large_lattice_nodes && enclosure_.radius == r0_ + o.close * spacing_ && !enclosure_.inside.empty ())
  {
    big_inside = std::move (enclosure_.inside);
    enclosure_ = Enclosure ();
    g = SdfGrid ();
  }
  const auto big_start = [&] {
    if (g.values.empty ())
    {
      g = signedDistance (big_inside, o.close * spacing_);
      blurStart (g, o.init_blur);
    }
  };
  // The smaller closing where it gives the same surface topology: the larger one is there for the gaps and thin
  // plates the smaller leaves open, and elsewhere only fills the ripple's valleys and concavities. The smaller blur
  // (of the smaller closing) where both closings agree on a topology at it that the larger blur changed.
  SdfGrid small, small_blur;
  SurfaceTopology small_t, small_blur_t;
  bool take_small_blur = false;
  std::string why;
  try
  {
    small = closedDistance (o.close_min, false);  // nothing after this asks for the smaller closing's enclosure
    if (try_blur_min)
    {
      small_blur = small;
      blurStart (small_blur, o.blur_min);
      small_blur_t = zeroLevelTopology (small_blur);
      take_small_blur = small_blur_t == big_small_blur_t && !(small_blur_t == big_t);
      if (take_small_blur)
        g = SdfGrid ();  // neither the larger closing's start nor the smaller's at the larger blur is taken now
      else
        small_blur = SdfGrid ();
    }
    blurStart (small, o.init_blur);
    small_t = zeroLevelTopology (small);
  }
  catch (const EnclosesNoVolume &)
  {
    why = "encloses nothing";
  }
  auto describe = [] (const SurfaceTopology &t) {
    return std::to_string (t.pieces) + (t.pieces == 1 ? " piece" : " pieces") + ", genus " + std::to_string (t.genus ());
  };
  char small_c[32], big_c[32];
  std::snprintf (small_c, sizeof small_c, "%g", o.close_min);
  std::snprintf (big_c, sizeof big_c, "%g", o.close);
  if (why.empty ())
  {
    if (small_t == big_t)
    {
      g = std::move (small);
      if (report)
      {
        report->grid_close_used = o.close_min;
        report->grid_close_choice = std::string ("the same topology as closing ") + big_c + ": " + describe (big_t);
      }
    }
    else
      why = describe (small_t);
  }
  if (!why.empty () && report)
    report->grid_close_choice = std::string ("closing ") + small_c + " " + why + ", closing " + big_c + " " + describe (big_t);
  // g has the larger closing's topology either way (the smaller closing is taken only where they agree).
  if (take_small_blur)
  {
    g = std::move (small_blur);
    if (report)
    {
      char buf[200];
      std::snprintf (buf, sizeof buf, "; blur %g: both closings give %zu piece(s), genus %ld, where the larger blur gives %zu, genus %ld",
                     o.blur_min, small_blur_t.pieces, small_blur_t.genus (), big_t.pieces, big_t.genus ());
      report->grid_close_used = o.close_min;
      report->grid_blur_used = o.blur_min;
      report->grid_close_choice += buf;
    }
  }
  big_start ();  // the larger closing's start, where it is taken and was freed
  return g;
}

void
GridWarmStart::requirePointsInside (const SdfGrid &g) const
{
  // A volumetric cloud lies inside its start (a 4-voxel plate: ~40 % of its points, the blur thins it; a solid: most),
  // a closed shell's points on or in it; a surface with holes (an open scan) encloses nothing: its occupied shell is
  // the only inside, the blur dissolves it and leaves the points outside (an open hemisphere: 0 %).
  std::size_t points_inside = 0;
  for (Eigen::Index p = 0; p < points_.rows (); ++p)
    points_inside += g.value (points_.row (p).data ()) < 0;
  if (10 * points_inside < std::size_t (points_.rows ()))
    throw EnclosesNoVolume ("the point cloud encloses no volume at the grid's spacing (" +
                            std::to_string (int (100.0 * double (points_inside) / double (points_.rows ()))) +
                            " % of its points inside the warm start: a surface cloud with holes?): use a network preset "
                            "(small_network, funsr) or a larger grid_cell");
}

double
GridWarmStart::cavityFraction () const
{
  const Enclosure &e = enclosureAt (r0_ + options_.grid.close * spacing_);
  std::size_t cavity = 0, shell = 0;
  for (std::size_t i = 0; i < e.inside.size (); ++i)
    if (e.inside[i])
      ++(e.occupied[i] ? shell : cavity);
  return cavity + shell ? double (cavity) / double (cavity + shell) : 0.0;
}

SdfGrid
GridWarmStart::surfaceStart (TrainingReport *report) const
{
  const std::size_t n = lattice_.nodes ();
  for (const double radius : {r0_ + options_.grid.close * spacing_, 4 * spacing_, 6 * spacing_, 9 * spacing_})
  {
    if (radius < r0_ + options_.grid.close * spacing_)
      continue;
    const Enclosure &e = enclosureAt (radius);
    if (e.inside.empty ())
      continue;
    const std::vector<unsigned char> &occupied = e.occupied, &enclosed_nodes = e.inside;
    // The cavity: enclosed and empty. The shell's nodes nearer the cavity than the outside are inside too, so the
    // interface is the shell's mid-surface, where the points are.
    std::vector<unsigned char> cavity = largeVector<unsigned char> (n);
    std::size_t cavity_count = 0;
    for (std::size_t i = 0; i < n; ++i)
      cavity_count += cavity[i] = enclosed_nodes[i] && !occupied[i];
    if (cavity_count == 0)
      continue;
    const std::vector<float> to_cavity = squaredDistanceTransform (cavity, lattice_.dims, options_.threads);
    const std::vector<float> to_outside = squaredDistanceTransform (enclosed_nodes, lattice_.dims, options_.threads, true);
    std::vector<unsigned char> &inside = cavity;  // the cavity and the shell's nodes nearer it, in place
    for (std::size_t i = 0; i < n; ++i)
      inside[i] = cavity[i] || (enclosed_nodes[i] && to_cavity[i] < to_outside[i]);
    SdfGrid s = signedDistance (inside, 0.0);
    // Within the shell, half the difference of the exact distances to the cavity and to the outside: zero on the
    // mid-surface to a fraction of a cell (the inside nodes alone place it to half a cell), slope 1 across it.
    for (std::size_t i = 0; i < n; ++i)
      if (enclosed_nodes[i] && occupied[i])
        s.values[i] = float (0.5 * lattice_.cell * (std::sqrt (double (to_cavity[i])) - std::sqrt (double (to_outside[i]))));
    blurStart (s, options_.grid.init_blur);
    // The points lie about its zero level (a noise-free cloud on it, a noisy one spread around it by less than the
    // shell's radius that closed around them); a spurious pocket between gaps of too small a shell leaves them far.
    std::vector<float> off (std::size_t (points_.rows ()));
    for (Eigen::Index p = 0; p < points_.rows (); ++p)
      off[std::size_t (p)] = std::fabs (s.value (points_.row (p).data ()));
    if (!(medianOf (std::move (off)) <= 0.5 * radius))
      continue;
    reportReading (report, "surface", radius / spacing_);
    return s;
  }
  throw EnclosesNoVolume ("the point cloud encloses no volume: no shell up to 9 point spacings around its points closes "
                          "(an open surface scan?): use a network preset (small_network, funsr)");
}

PointMatrix
GridWarmStart::pullTargets (const SdfGrid &g, bool every_point) const
{
  // The boundary: points with a node within rb that no point is near: the cloud's own surface, also where the
  // closing covered it (a concavity's floor, a gap's faces), so the pull loss can move the closed start back to it.
  // Only those near the start's zero level are targets: a blob the start's blur and closing dissolved (speckle
  // that outlived the speckle filter) would otherwise be pulled back into a crumb.
  const std::vector<unsigned char> near = every_point ? std::vector<unsigned char> () : occupancy (r0_);
  const double band = options_.grid.target_band * lattice_.cell;
  std::vector<Eigen::Index> keep;
  for (Eigen::Index p = 0; p < points_.rows (); ++p)
    if ((band <= 0 || std::fabs (g.value (points_.row (p).data ())) <= band) &&
        (every_point || forNodesNear (points_.row (p).data (), rb_, [&] (std::size_t node) { return near[node] == 0; })))
      keep.push_back (p);
  PointMatrix targets (Eigen::Index (keep.size ()), 3);
  for (std::size_t i = 0; i < keep.size (); ++i)
    targets.row (Eigen::Index (i)) = points_.row (keep[i]);
  return targets;
}

void
GridWarmStart::levelThroughPoints (SdfGrid &g, PointMatrix *boundary, TrainingReport *report) const
{
  std::vector<float> at (std::size_t (points_.rows ()));
  for (Eigen::Index p = 0; p < points_.rows (); ++p)
    at[std::size_t (p)] = g.value (points_.row (p).data ());
  const float median = medianOf (std::move (at));
  for (float &v : g.values)
    v -= median;
  if (report)
  {
    report->cloud_kind = "surface";
    report->shell_radius = 0;
    report->level_shift = -double (median) / spacing_;
  }
  if (boundary)
    *boundary = pullTargets (g, true);
}

double
GridWarmStart::shareNearSurface (const SdfGrid &g) const
{
  const double band = (options_.grid.target_band > 0 ? options_.grid.target_band : 3.0) * lattice_.cell;
  std::size_t near = 0;
  for (Eigen::Index p = 0; p < points_.rows (); ++p)
    near += std::fabs (g.value (points_.row (p).data ())) <= band;
  return double (near) / double (std::max<Eigen::Index> (1, points_.rows ()));
}

void
GridWarmStart::reportReading (TrainingReport *report, const char *kind, double shell_radius) const
{
  if (!report)
    return;
  report->cloud_kind = kind;
  report->shell_radius = shell_radius;
  report->grid_close_used = -1;  // a surface reading closes nothing
  report->grid_blur_used = options_.grid.init_blur;
  report->grid_close_choice.clear ();
}

SdfGrid
GridWarmStart::orientedStart (const PointMatrix &normals, TrainingReport *report) const
{
  SdfGrid s = lattice_;
  const std::size_t n = s.nodes ();
  checkMemory (double (n) * 18.0, "the oriented start of " + std::to_string (n) + " nodes", "raise -grid_cell");
  // Near the points (3 cells): the points' tangent planes, weighted by a Gaussian of their distance (IMLS: one
  // point's plane alone flips where the nearest point is across a thin part or off by its noise). A kd-tree's exact
  // search for every node of the box is slow where nodes are far from all points; there only the sign matters.
  const double band = 3.0 * s.cell, h2 = std::pow (2.5 * spacing_, 2);
  std::vector<float> weight = largeVector (n, 0.f);  // > 0: a node within the band of a point
  assignLarge (s.values, n, 0.f);
  for (Eigen::Index p = 0; p < points_.rows (); ++p)
    forNodesNear (points_.row (p).data (), band, [&] (std::size_t node) {
      const std::size_t i = node % std::size_t (s.dims[0]), j = (node / std::size_t (s.dims[0])) % std::size_t (s.dims[1]),
                        k = node / (std::size_t (s.dims[0]) * std::size_t (s.dims[1]));
      const Eigen::Vector3f x = (s.origin + s.cell * Eigen::Vector3d (double (i), double (j), double (k))).cast<float> ();
      const Eigen::RowVector3f d = x.transpose () - points_.row (p);
      const float w = float (std::exp (-double (d.squaredNorm ()) / h2)) + 1e-30f;
      s.values[node] += w * d.dot (normals.row (p));
      weight[node] += w;
      return false;
    });
  // Farther: the side whose band nodes are nearer, at half the difference of the distances to either side's.
  std::vector<unsigned char> outside = largeVector<unsigned char> (n, 0), inside = largeVector<unsigned char> (n, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (weight[i] > 0)
    {
      s.values[i] /= weight[i];
      (s.values[i] > 0 ? outside : inside)[i] = 1;
    }
  const std::vector<float> to_outside = squaredDistanceTransform (outside, s.dims, options_.threads);
  const std::vector<float> to_inside = squaredDistanceTransform (inside, s.dims, options_.threads);
  for (std::size_t i = 0; i < n; ++i)
    if (weight[i] == 0)
      s.values[i] = float (0.5 * s.cell * (std::sqrt (double (to_inside[i])) - std::sqrt (double (to_outside[i]))));
  blurStart (s, options_.grid.init_blur);
  reportReading (report, "oriented", 0);
  return s;
}

namespace
{
/** The warm start from the points alone: a solid's occupancy, or a surface's mid-shell, as `kind` says or (Automatic)
  * as the data say; `boundary` gets the pull targets. Throws EnclosesNoVolume where neither reading has an inside. */
SdfGrid
readFromPoints (const GridWarmStart &warm, CloudKind kind, PointMatrix *boundary, TrainingReport *report,
                bool *read_as_solid = nullptr)
{
  // A tenth of the enclosed space empty: points around a cavity, not filling a solid (whose closing leaves none).
  bool surface = kind == CloudKind::Surface || (kind == CloudKind::Automatic && warm.cavityFraction () > 0.1);
  const auto solid = [&] {
    // A clean scan's shell leaks through its sampling gaps: refused at once.
    SdfGrid s = warm.chosenStart (report, kind == CloudKind::Automatic);
    warm.requirePointsInside (s);
    return s;
  };
  SdfGrid g;
  if (surface)
    try
    {
      g = warm.surfaceStart (report);
    }
    catch (const EnclosesNoVolume &)
    {
      if (kind != CloudKind::Automatic)
        throw;
      surface = false;  // empty space enclosed, yet no shell's mid-surface meets the points: read it as a solid
      g = solid ();
    }
  else
    try
    {
      g = solid ();
    }
    catch (const EnclosesNoVolume &no_solid)
    {
      if (kind != CloudKind::Automatic)
        throw;
      try  // no solid: points on a surface with gaps wider than the closing, perhaps
      {
        g = warm.surfaceStart (report);
        surface = true;
      }
      catch (const EnclosesNoVolume &)
      {
        throw no_solid;  // neither reading: the solid's reason
      }
    }
  if (!surface && report)
    report->cloud_kind = "volumetric";
  if (read_as_solid)
    *read_as_solid = !surface;
  if (boundary)
    *boundary = warm.pullTargets (g, surface);
  return g;
}
} // namespace

namespace
{
/** A scan's normals' spread over the point spacing below which its normals are its reading (see initialGrid). */
constexpr double kCleanScan = 0.2;
/** The same for a scan that closes into a solid with no cavity (a thin part). */
constexpr double kThinScan = 0.6;
/** The share of a scan's points more near the closing's solid's surface than near the shell's mid-surface above
  * which the mid-surface has lost a part. */
constexpr double kLostPart = 0.03;
} // namespace

SdfGrid
GridPull::initialGrid (const PointMatrix &points, PointMatrix *boundary, TrainingReport *report,
                       const PointMatrix *normals) const
{
  const CloudKind kind = options_.grid.cloud_kind;
  const GridWarmStart warm (points, options_);
  const auto estimate = [&] { return estimateOrientedNormals (points, options_.grid.normal_neighbours, options_.threads); };
  const auto oriented_by = [&] (const PointMatrix &n) {
    SdfGrid g = warm.orientedStart (n, report);
    if (report)
      report->normals_estimated = !normals;
    if (boundary)
      *boundary = warm.pullTargets (g, true);
    return g;
  };
  const auto oriented = [&] { return normals ? oriented_by (*normals) : oriented_by (estimate ()); };
  // The sign from the normals needs no inside (every point is a target): asked for, or for an open scan. Not first on
  // a closed scan: its start from the points alone was as good or better on the closed test scans (docs/benchmarks.md,
  // "Surface clouds"). Over a closed surface the normals integrate to zero, over an open scan to the area of what is
  // missing (the mean of a half sphere's is 0.5 long): a closed-looking cloud is first read from its points alone.
  // Without normals every cloud is, since PCA normals of points filling a solid mean nothing (their mean was 0.5 long
  // on a solid torus's lattice): estimated ones are for a cloud that encloses nothing, or for the slab below.
  if (kind == CloudKind::Oriented)
    return oriented ();
  if (kind == CloudKind::Automatic)
  {
    if (normals && normals->colwise ().mean ().norm () >= 0.2f)
      return oriented ();
    // A scan (not a lattice of voxel centres) without normals gets estimated ones, and their spread along the normal
    // against the point spacing: about 0 on a clean scan (a CAD part's samples: 0–0.11 on the test shapes), 0.28–0.55
    // at 0.1 mm of noise, 0.76–0.88 at 0.5 mm. Where it is clean its normals are the better reading: a thin arch or a
    // plate's two faces, which a closing merges at the spacing of 10 000 points, keep apart.
    PointMatrix estimated;
    double noise = 1;  // the spread over the spacing; 1 where not measured
    if (!normals && !warm.onLattice ())
    {
      std::vector<float> spread;
      estimated = estimateOrientedNormals (points, options_.grid.normal_neighbours, options_.threads, &spread);
      noise = medianOf (std::move (spread)) / warm.spacing ();
      if (report)
        report->noise_spacings = noise;
      if (noise < kCleanScan)
        return oriented_by (estimated);
    }
    bool solid = false;
    SdfGrid g;
    try
    {
      g = readFromPoints (warm, kind, boundary, report, &solid);
    }
    catch (const EnclosesNoVolume &)
    {
      return estimated.rows () ? oriented_by (estimated) : oriented ();  // nothing enclosed: an open scan after all
    }
    // A noisy open scan closes into a slab that holds its points, as a solid's voxels do; but its points are samples,
    // not a lattice of voxel centres, and their normals, estimated, agree on one side (a solid's lattice gives PCA
    // normals that mean nothing, hence the lattice test first). A scan closed into a solid with no cavity is thinner
    // than the closing everywhere (a plate, or a narrow tube under noise): its normals tell the faces apart where the
    // noise leaves them (0.1 mm on a 1.5 mm plate); the closing's solid, its level moved to the points, is what is
    // left under more noise.
    if (warm.onLattice ())
      return g;
    if (solid && !normals && (noise < kThinScan || estimated.colwise ().mean ().norm () >= 0.2f))
      return oriented_by (estimated);
    if (solid)
    {
      warm.levelThroughPoints (g, boundary, report);
      return g;
    }
    // A closed shell's mid-surface drops a part thinner than the shell, with no cavity of its own (an atlas's arch
    // under 0.5 mm of noise): its points are left far from the start's surface. The closing's solid keeps it; its
    // level moved to the points, it is taken where it has more points near its surface.
    // (Where the mid-surface already has all but kLostPart of the points near it, the solid cannot have more.)
    const double near_mid = warm.shareNearSurface (g);
    if (near_mid >= 1.0 - kLostPart)
      return g;
    TrainingReport closed = report ? *report : TrainingReport ();
    try
    {
      SdfGrid s = warm.chosenStart (&closed, true);
      warm.requirePointsInside (s);
      warm.levelThroughPoints (s, nullptr, &closed);
      if (warm.shareNearSurface (s) > near_mid + kLostPart)
      {
        g = std::move (s);
        if (report)
          *report = std::move (closed);  // the mid-surface's report with the solid's reading over it
        if (boundary)
          *boundary = warm.pullTargets (g, true);
      }
    }
    catch (const EnclosesNoVolume &)
    {
    }
    return g;
  }
  return readFromPoints (warm, kind, boundary, report);
}
} // namespace detail
} // namespace pcl_neural_sdf
