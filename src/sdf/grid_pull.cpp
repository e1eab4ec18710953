#include <pcl_neural_sdf/mesh/memory_limit.h>
#include "sdf/grid_pull.h"
#include "mesh/grid_flood.h"
#include "mesh/marching_cubes.h"
#include "sdf/training_schedule.h"

#include <pcl_neural_sdf/mesh/components.h>
#include <pcl_neural_sdf/sdf/query_sampling.h>

#include <algorithm>
#include <functional>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <omp.h>
#include <stdexcept>
#include <string>

namespace pcl_neural_sdf
{
namespace detail
{
namespace
{
using Clock = std::chrono::steady_clock;
constexpr std::size_t kMaxNodes = std::size_t (1) << 27;

double
secondsSince (Clock::time_point t0)
{
  return std::chrono::duration<double> (Clock::now () - t0).count ();
}

/** The cell of p: its lowest corner and local coordinates, for p inside the grid's box. */
void
locate (const SdfGrid &g, const float *p, int ijk[3], float u[3])
{
  for (int a = 0; a < 3; ++a)
  {
    const double x = std::clamp ((double (p[a]) - g.origin[a]) / g.cell, 0.0, double (g.dims[a] - 1));
    ijk[a] = std::min (int (x), g.dims[a] - 2);
    u[a] = float (x - ijk[a]);
  }
}

/** Node offsets of a cell's 8 corners (corner = dx + 2·dy + 4·dz). */
std::array<std::ptrdiff_t, 8>
cornerOffsets (const SdfGrid &g)
{
  std::array<std::ptrdiff_t, 8> off{};
  for (int c = 0; c < 8; ++c)
    off[c] = std::ptrdiff_t (g.index (c & 1, (c >> 1) & 1, c >> 2));
  return off;
}

/** Calls fn (start, stride) for the first node of every line of nodes along axis a (x fastest). */
template <typename Fn>
void
forEachLine (const std::array<int, 3> &dims, int a, Fn &&fn)
{
  const std::size_t strides[3] = {1, std::size_t (dims[0]), std::size_t (dims[0]) * dims[1]};
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  for (int j = 0; j < dims[c]; ++j)
    for (int i = 0; i < dims[b]; ++i)
      fn (i * strides[b] + j * strides[c], strides[a]);
}

/** Trilinear weights of a cell's 8 corners (corner = dx + 2·dy + 4·dz) at local coordinates u, and (b non-null) their
  * derivatives for a cell of size h. */
template <typename T>
void
cornerWeights (const float u[3], T h, T a[8], T (*b)[3] = nullptr)
{
  for (int k = 0; k < 8; ++k)
  {
    const int d[3] = {k & 1, (k >> 1) & 1, k >> 2};
    T w[3], dw[3];
    for (int i = 0; i < 3; ++i)
    {
      w[i] = d[i] ? T (u[i]) : T (1) - T (u[i]);
      dw[i] = (d[i] ? T (1) : T (-1)) / h;
    }
    a[k] = w[0] * w[1] * w[2];
    if (b)
    {
      b[k][0] = dw[0] * w[1] * w[2];
      b[k][1] = w[0] * dw[1] * w[2];
      b[k][2] = w[0] * w[1] * dw[2];
    }
  }
}

/** One line of the 1-D transform: d[q] = min_p (q − p)² + f[p] (lower envelope of parabolas). */
void
distanceTransform1d (const double *f, int n, double *d, std::vector<int> &v, std::vector<double> &z)
{
  v.resize (n);
  z.resize (n + 1);
  int k = 0;
  v[0] = 0;
  z[0] = -std::numeric_limits<double>::infinity ();
  z[1] = std::numeric_limits<double>::infinity ();
  for (int q = 1; q < n; ++q)
  {
    auto meet = [&] (int p) { return ((f[q] + double (q) * q) - (f[p] + double (p) * p)) / (2.0 * (q - p)); };
    double s = meet (v[k]);
    while (s <= z[k])  // z[0] = −∞ ends it
      s = meet (v[--k]);
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = std::numeric_limits<double>::infinity ();
  }
  k = 0;
  for (int q = 0; q < n; ++q)
  {
    while (z[k + 1] < q)
      ++k;
    d[q] = double (q - v[k]) * (q - v[k]) + f[v[k]];
  }
}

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

/** Separable Gaussian blur (σ in cells, edges clamped), in place. */
void
blur (SdfGrid &g, double sigma)
{
  if (sigma <= 0)
    return;
  const std::vector<float> w = gaussianWeights (sigma);
  const int r = int (w.size () / 2);
  std::vector<float> line, out;
  for (int a = 0; a < 3; ++a)
  {
    const int n = g.dims[a];
    line.resize (n);
    out.resize (n);
    forEachLine (g.dims, a, [&] (std::size_t start, std::size_t stride) {
      for (int i = 0; i < n; ++i)
        line[i] = g.values[start + i * stride];
      for (int i = 0; i < n; ++i)
      {
        float acc = 0;
        for (int o = -r; o <= r; ++o)
          acc += w[o + r] * line[std::clamp (i + o, 0, n - 1)];
        out[i] = acc;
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
  * each at σ = 2); the blurred occupancy moves them 0.14 (docs/benchmarks.md, "Blurring the occupancy"). The blend
  * keeps the field a distance far from the surface (the target band, the uniform queries). */
void
blurOccupancy (SdfGrid &g, double sigma)
{
  if (sigma <= 0)
    return;
  SdfGrid occ;
  occ.dims = g.dims;
  occ.values.resize (g.values.size ());
  for (std::size_t i = 0; i < g.values.size (); ++i)
    occ.values[i] = g.values[i] < 0 ? 1.f : 0.f;
  blur (occ, sigma);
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
  * cells of the zero level takes the weighted mean of the trilinear values at node + k·cell·t, k = −⌈3σ⌉ … ⌈3σ⌉,
  * t = d − (d·n)n with n the field's normal there (central differences). Tangent only, because a blur across a
  * face moves it where the face is part of something thin (a 3 mm lamina across the sweep thins), and jitter that
  * moves frames within their planes does not move a face whose normal is the sweep's (atlas, vertebra: CD-L1 +0.02 mm
  * with d itself, +0.004 / +0.011 tangent; docs/benchmarks.md). A farther node keeps its value (a mean over
  * ±⌈3σ⌉ cells cannot change its sign there; targets and queries are within 3 cells of the zero level). */
void
blurAlong (SdfGrid &g, const Eigen::Vector3d &d, double sigma, int threads)
{
  if (sigma <= 0)
    return;
  const std::vector<float> w = gaussianWeights (sigma);
  const int r = int (w.size () / 2);
  const SdfGrid src = g;
  const float reach = float ((r + 3) * g.cell);
  const Eigen::Vector3d step = d.normalized () * g.cell;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads > 0 ? threads : omp_get_num_procs ())
  for (int k = 0; k < g.dims[2]; ++k)
    for (int j = 0; j < g.dims[1]; ++j)
      for (int i = 0; i < g.dims[0]; ++i)
      {
        const std::size_t node = g.index (i, j, k);
        if (std::fabs (src.values[node]) > reach)
          continue;
        const Eigen::Vector3d p = g.origin + g.cell * Eigen::Vector3d (i, j, k);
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
        for (int o = -r; o <= r; ++o)
        {
          const Eigen::Vector3f q = (p + double (o) * st).cast<float> ();
          acc += w[o + r] * src.sample (q.data ());
        }
        g.values[node] = acc;
      }
}

/** The queries inside the grid's box (the outer lattice reaches [-1, 1]³: outside the box a query tells the grid
  * nothing), each with its cell, local coordinates and target, located once. */
struct CellQueries
{
  std::vector<std::size_t> cell_base;  ///< lowest corner node of the query's cell
  std::vector<float> local;            ///< 3 per query
  std::vector<float> qt;               ///< query then target, 6 per query
  std::size_t uniform = 0;             ///< of them, from the uniform lattices

  static CellQueries inside (const SdfGrid &g, const QuerySamples &samples)
  {
    CellQueries out;
    for (Eigen::Index i = 0; i < samples.queries.rows (); ++i)
    {
      const float *q = samples.queries.row (i).data ();
      bool in = true;
      for (int a = 0; a < 3; ++a)
        in = in && q[a] >= g.origin[a] && q[a] <= g.origin[a] + g.cell * (g.dims[a] - 1);
      if (!in)
        continue;
      int ijk[3];
      float u[3];
      locate (g, q, ijk, u);
      out.cell_base.push_back (g.index (ijk[0], ijk[1], ijk[2]));
      out.local.insert (out.local.end (), u, u + 3);
      out.qt.insert (out.qt.end (), q, q + 3);
      out.qt.insert (out.qt.end (), samples.targets.row (i).data (), samples.targets.row (i).data () + 3);
      out.uniform += std::size_t (i) >= samples.num_near;
    }
    return out;
  }
};

/** Sparse Adam over the nodes a step touched (LibTorch's SparseAdam: moments of untouched nodes stay as they are). */
struct SparseAdam
{
  SparseAdam (std::size_t n, double b1, double b2) : m (n, 0.f), v (n, 0.f), beta1 (b1), beta2 (b2) {}
  void step (std::vector<float> &values, std::vector<float> &grad, const std::vector<std::size_t> &touched, double lr,
             int t)
  {
    const double bc1 = 1 - std::pow (beta1, t), bc2 = 1 - std::pow (beta2, t);
    const float b1 = float (beta1), b2 = float (beta2), step_size = float (lr / bc1), inv_bc2 = float (1 / bc2);
    for (std::size_t node : touched)
    {
      const float gr = grad[node];
      m[node] = b1 * m[node] + (1 - b1) * gr;
      v[node] = b2 * v[node] + (1 - b2) * gr * gr;
      values[node] -= step_size * m[node] / (std::sqrt (v[node] * inv_bc2) + 1e-8f);
      grad[node] = 0;
    }
  }
  std::vector<float> m, v;
  double beta1, beta2;
};
} // namespace

float
SdfGrid::sample (const float *p, float *gradient) const
{
  int ijk[3];
  float u[3], outside[3];
  bool clamped[3];
  locate (*this, p, ijk, u);
  for (int a = 0; a < 3; ++a)
  {
    const double x = (double (p[a]) - origin[a]) / cell, xc = std::clamp (x, 0.0, double (dims[a] - 1));
    outside[a] = float ((x - xc) * cell);
    clamped[a] = x != xc;
  }
  const std::size_t base = index (ijk[0], ijk[1], ijk[2]);
  const auto off = cornerOffsets (*this);
  float a[8], b[8][3], s = 0, g[3] = {0, 0, 0};
  cornerWeights (u, float (cell), a, b);
  for (int c = 0; c < 8; ++c)
  {
    const float v = values[base + off[c]];
    s += a[c] * v;
    for (int i = 0; i < 3; ++i)
      g[i] += b[c][i] * v;
  }
  const float out = std::sqrt (outside[0] * outside[0] + outside[1] * outside[1] + outside[2] * outside[2]);
  if (gradient)
    for (int i = 0; i < 3; ++i)
      gradient[i] = (clamped[i] ? 0.f : g[i]) + (out > 0 ? outside[i] / out : 0.f);
  return s + out;
}

bool
queryLossGradient (const float c[8], const float u[3], float h, const float q[3], const float t[3], bool squared,
                   double lambda_scc, float scale, float dc[8], double &pull, double &scc)
{
  double a[8], b[8][3], s = 0, g[3] = {0, 0, 0};
  cornerWeights (u, double (h), a, b);
  for (int k = 0; k < 8; ++k)
  {
    s += a[k] * c[k];
    for (int i = 0; i < 3; ++i)
      g[i] += b[k][i] * c[k];
  }
  const double gn = std::sqrt (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  if (!(gn > 1e-12))
    return false;
  double n[3], d[3];
  for (int i = 0; i < 3; ++i)
  {
    n[i] = g[i] / gn;
    d[i] = q[i] - s * n[i] - t[i];
  }
  const double dn = std::sqrt (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  pull = squared ? dn * dn : dn;
  // D = ∂pull/∂d; F = ∂cos/∂d; E = ∂cos/∂g at fixed d (cos = n·d/‖d‖).
  double D[3], F[3] = {0, 0, 0}, E[3] = {0, 0, 0};
  for (int i = 0; i < 3; ++i)
    D[i] = squared ? 2 * d[i] : (dn > 1e-12 ? d[i] / dn : 0.0);
  scc = 0;
  if (lambda_scc > 0)
  {
    const double cos = dn > 1e-12 ? (n[0] * d[0] + n[1] * d[1] + n[2] * d[2]) / dn : 0.0;
    scc = 1.0 - cos;
    if (dn > 1e-12)
      for (int i = 0; i < 3; ++i)
      {
        const double e = d[i] / dn;
        F[i] = (n[i] - cos * e) / dn;
        E[i] = (e - cos * n[i]) / gn;
      }
  }
  // ∂L/∂s = −(D − λF)·n;  ∂L/∂g = −(s/‖g‖)·P(D − λF) − λE, with P = I − n nᵀ the projection across n.
  double r[3], rn = 0;
  for (int i = 0; i < 3; ++i)
  {
    r[i] = D[i] - lambda_scc * F[i];
    rn += r[i] * n[i];
  }
  const double ls = -rn;
  double lg[3];
  for (int i = 0; i < 3; ++i)
    lg[i] = -(s / gn) * (r[i] - rn * n[i]) - lambda_scc * E[i];
  for (int k = 0; k < 8; ++k)
    dc[k] += scale * float (ls * a[k] + lg[0] * b[k][0] + lg[1] * b[k][1] + lg[2] * b[k][2]);
  return true;
}

std::vector<float>
squaredDistanceTransform (const std::vector<unsigned char> &feature, const std::array<int, 3> &dims)
{
  const std::size_t n = std::size_t (dims[0]) * dims[1] * dims[2];
  const double far = 1e20;
  std::vector<double> f (n);
  for (std::size_t i = 0; i < n; ++i)
    f[i] = feature[i] ? 0.0 : far;
  std::vector<double> line, out;
  std::vector<int> v;
  std::vector<double> z;
  for (int a = 0; a < 3; ++a)
  {
    const int len = dims[a];
    line.resize (len);
    out.resize (len);
    forEachLine (dims, a, [&] (std::size_t start, std::size_t stride) {
      for (int i = 0; i < len; ++i)
        line[i] = f[start + i * stride];
      distanceTransform1d (line.data (), len, out.data (), v, z);
      for (int i = 0; i < len; ++i)
        f[start + i * stride] = std::min (out[i], far);
    });
  }
  return std::vector<float> (f.begin (), f.end ());
}

SurfaceTopology
zeroLevelTopology (const SdfGrid &g)
{
  std::vector<float> values = g.values;
  const int dims[3] = {g.dims[0], g.dims[1], g.dims[2]};
  pcl::PolygonMesh mesh;
  marchingCubes (values, dims, g.origin, g.cell, 0.0, 1.0, Eigen::Vector3d::Zero (), mesh);
  SurfaceTopology t;
  const TriangleMesh tm = TriangleMesh::fromPolygonMesh (mesh, true);
  if (tm.faces.empty ())
    return t;
  componentLabels (tm, t.pieces);
  t.euler = long (tm.vertices.size ()) - long (tm.faces.size ()) / 2;
  return t;
}

/** Replaces the chosen start `g` (of topology `chosen`) by the start at a smaller blur where that blur's starts at
  * both closings (`start_at (close_min)`, `start_at (close)`) have the same pieces and genus and those differ: the data
  * show the feature at either closing, and only the larger blur took it (a thin arch cut; a noise tunnel is filled by
  * the larger closing, so the two disagree and `g` stays). The smaller closing's start is taken. */
void
chooseSmallerBlur (SdfGrid &g, const SurfaceTopology &chosen, const std::function<SdfGrid (double)> &start_at,
                   double close_min, double close, double blur_min, TrainingReport *report)
{
  SdfGrid small, big;
  try
  {
    small = start_at (close_min);
    big = start_at (close);
  }
  catch (const EnclosesNoVolume &)
  {
    return;
  }
  const SurfaceTopology t = zeroLevelTopology (small);
  if (!(t == zeroLevelTopology (big)) || t == chosen)
    return;
  g = std::move (small);
  if (!report)
    return;
  char buf[200];
  std::snprintf (buf, sizeof buf, "; blur %g: both closings give %zu piece(s), genus %ld, where the larger blur gives %zu, genus %ld",
                 blur_min, t.pieces, t.genus (), chosen.pieces, chosen.genus ());
  report->grid_close_used = close_min;
  report->grid_blur_used = blur_min;
  report->grid_close_choice += buf;
}

SdfGrid
GridPull::initialGrid (const PointMatrix &points, PointMatrix *boundary, TrainingReport *report) const
{
  const NeuralSdfOptions &o = options_;
  if (points.rows () < 2)
    throw std::invalid_argument ("the grid field needs at least 2 points");
  float median_nn = 0;
  kthNeighbourDistance (points, 1, o.threads, &median_nn);
  if (median_nn <= 0)
    throw std::invalid_argument ("the point cloud's points all coincide");
  const double spacing = median_nn;

  SdfGrid g;
  g.cell = o.grid_cell * spacing;
  const Eigen::Vector3f lo = points.colwise ().minCoeff (), hi = points.colwise ().maxCoeff ();
  // A whole number of cells, so that on a voxelised cloud (a lattice of the point spacing) the nodes are the voxel
  // centres: then the occupied nodes are the voxels and the start's interface their faces. At an arbitrary offset u
  // of the nodes against the centres (per axis, the same on all three) the 0.9-spacing occupancy below put the
  // interface up to 0.7 spacing outside the faces (u = 0.7) and 0.1 inside (u = 0.9), a per-cloud outward bias of
  // about 0.3 spacing on average (docs/benchmarks.md, "The grid's lattice").
  const double margin = std::ceil (o.padding * double ((hi - lo).maxCoeff ()) / g.cell + 3) * g.cell;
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
                                 " nodes (more than 2^27): raise grid_cell (now " + std::to_string (o.grid_cell) +
                                 " point spacings)");
  }
  const std::size_t n = g.nodes ();
  // The field, its Adam moments and gradient, the warm start's distance transforms and blurs, the occupancy masks.
  checkMemory (double (n) * 48, "the grid field of " + std::to_string (n) + " nodes",
               "raise grid_cell (now " + std::to_string (o.grid_cell) + " point spacings)");

  // Occupied: within r of a point (0.9 spacing covers a lattice's nodes; 0.9 cell keeps a thin shell closed).
  // rb (boundary points: a node within rb that no point is near): 1.7 cells covers every offset of a voxelised
  // cloud's lattice against the grid's nodes (half a cell on each axis needs 1.66; at 1.65 the held-out vertebra at
  // 0.5 mm tracking noise had no boundary point at all).
  // A closing of radius R: occupy within r + R, then move the signed distance of that set inward by R.
  const double r0 = 0.9 * std::max (spacing, g.cell), rb = r0 + 0.8 * g.cell;
  auto forNodesNear = [&] (const float *p, double radius, auto &&fn) {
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
  };
  std::vector<unsigned char> near (boundary ? n : 0, 0);
  if (boundary)
    for (Eigen::Index p = 0; p < points.rows (); ++p)
      forNodesNear (points.row (p).data (), r0, [&] (std::size_t node) {
        near[node] = 1;
        return false;
      });

  // The start closed by `close_spacings` and blurred by `blur` cells: occupancy, outside, signed distance, blurs.
  auto startValues = [&] (double close_spacings, double blur_cells) {
    const double close = close_spacings * spacing, r = r0 + close;
    std::vector<unsigned char> occupied (n, 0);
    for (Eigen::Index p = 0; p < points.rows (); ++p)
      forNodesNear (points.row (p).data (), r, [&] (std::size_t node) {
        occupied[node] = 1;
        return false;
      });
    // Outside: what the box border reaches through unoccupied nodes (6-connected).
    const std::vector<unsigned char> outside =
        floodFromBorder ({g.dims[0], g.dims[1], g.dims[2]}, [&] (std::int64_t node) { return !occupied[node]; });
    std::vector<unsigned char> inside (n);
    std::size_t inside_count = 0;
    for (std::size_t i = 0; i < n; ++i)
      inside_count += inside[i] = !outside[i];
    if (inside_count == 0 || inside_count == n)
      throw EnclosesNoVolume ("the point cloud encloses no volume at the grid's spacing (a surface cloud with holes?): "
                                   "use a network preset (fast, funsr) or a larger grid_cell");
    // Signed distance to the interface (half a cell each side of it), negative inside.
    const std::vector<float> to_inside = squaredDistanceTransform (inside, g.dims);
    const std::vector<float> to_outside = squaredDistanceTransform (outside, g.dims);
    SdfGrid s;
    s.dims = g.dims;
    s.origin = g.origin;
    s.cell = g.cell;
    s.values.resize (n);
    for (std::size_t i = 0; i < n; ++i)
      s.values[i] = float (g.cell * (inside[i] ? -(std::sqrt (to_outside[i]) - 0.5) : std::sqrt (to_inside[i]) - 0.5) + close);
    if (o.grid_blur_occupancy)
      blurOccupancy (s, blur_cells);
    else
      blur (s, blur_cells);
    // More blur along the sweep, the same Gaussian in all: along it the variances add (σ² + σ_extra² = (fσ)²).
    const Eigen::Vector3d along (o.sweep_direction[0], o.sweep_direction[1], o.sweep_direction[2]);
    if (o.grid_sweep_blur > 1 && along.norm () > 0)
      blurAlong (s, along, blur_cells * std::sqrt (o.grid_sweep_blur * o.grid_sweep_blur - 1), o.threads);
    return s;
  };
  g = startValues (o.grid_close, o.grid_init_blur);
  if (report)
  {
    report->grid_close_used = o.grid_close;
    report->grid_blur_used = o.grid_init_blur;
  }
  if (o.grid_close_min >= 0 && o.grid_close_min < o.grid_close)
  {
    // The smaller closing where it gives the same surface topology: the larger one is there for the gaps and thin
    // plates the smaller leaves open, and elsewhere only fills the ripple's valleys and concavities.
    SdfGrid small;
    std::string why;
    try
    {
      small = startValues (o.grid_close_min, o.grid_init_blur);
    }
    catch (const EnclosesNoVolume &)
    {
      why = "encloses nothing";
    }
    const SurfaceTopology big_t = zeroLevelTopology (g);
    auto describe = [] (const SurfaceTopology &t) {
      return std::to_string (t.pieces) + (t.pieces == 1 ? " piece" : " pieces") + ", genus " + std::to_string (t.genus ());
    };
    char small_c[32], big_c[32];
    std::snprintf (small_c, sizeof small_c, "%g", o.grid_close_min);
    std::snprintf (big_c, sizeof big_c, "%g", o.grid_close);
    if (why.empty ())
    {
      const SurfaceTopology small_t = zeroLevelTopology (small);
      if (small_t == big_t)
      {
        g = std::move (small);
        if (report)
        {
          report->grid_close_used = o.grid_close_min;
          report->grid_close_choice = std::string ("the same topology as closing ") + big_c + ": " + describe (big_t);
        }
      }
      else
        why = describe (small_t);
    }
    if (!why.empty () && report)
      report->grid_close_choice = std::string ("closing ") + small_c + " " + why + ", closing " + big_c + " " + describe (big_t);
    if (o.grid_blur_min >= 0 && o.grid_blur_min < o.grid_init_blur)
      // g has the larger closing's topology either way (the smaller closing is taken only where they agree).
      chooseSmallerBlur (g, big_t, [&] (double close) { return startValues (close, o.grid_blur_min); }, o.grid_close_min,
                         o.grid_close, o.grid_blur_min, report);
  }

  // A volumetric cloud lies inside its start (a 4-voxel plate: ~40 % of its points, the blur thins it; a solid: most),
  // a closed shell's points on or in it; a surface with holes (an open scan) encloses nothing: its occupied shell is
  // the only inside, the blur dissolves it and leaves the points outside (an open hemisphere: 0 %).
  std::size_t points_inside = 0;
  for (Eigen::Index p = 0; p < points.rows (); ++p)
    points_inside += g.sample (points.row (p).data ()) < 0;
  if (10 * points_inside < std::size_t (points.rows ()))
    throw EnclosesNoVolume ("the point cloud encloses no volume at the grid's spacing (" +
                            std::to_string (int (100.0 * double (points_inside) / double (points.rows ()))) +
                            " % of its points inside the warm start: a surface cloud with holes?): use a network preset "
                            "(fast, funsr) or a larger grid_cell");
  if (!boundary)
    return g;
  // The boundary: points with a node within rb that no point is near: the cloud's own surface, also where the
  // closing covered it (a concavity's floor, a gap's faces), so the pull loss can move the closed start back to it.
  // Only those near the start's zero level are targets: a blob the start's blur and closing dissolved (speckle
  // that outlived the speckle filter) would otherwise be pulled back into a crumb.
  const double band = o.grid_target_band * g.cell;
  std::vector<Eigen::Index> keep;
  for (Eigen::Index p = 0; p < points.rows (); ++p)
    if ((band <= 0 || std::fabs (g.sample (points.row (p).data ())) <= band) &&
        forNodesNear (points.row (p).data (), rb, [&] (std::size_t node) { return near[node] == 0; }))
      keep.push_back (p);
  boundary->resize (Eigen::Index (keep.size ()), 3);
  for (std::size_t i = 0; i < keep.size (); ++i)
    boundary->row (Eigen::Index (i)) = points.row (keep[i]);
  return g;
}

SdfGrid
GridPull::train (const PointMatrix &points, TrainingReport &rep, const ProgressCallback &callback,
                 int callback_interval) const
{
  const NeuralSdfOptions &o = options_;
  const auto t_sampling = Clock::now ();
  PointMatrix boundary;
  SdfGrid g = initialGrid (points, &boundary, &rep);
  requireMoreThanKnn (std::size_t (boundary.rows ()), "boundary points", o);
  const QuerySamples samples = QuerySampler (o).sample (boundary, o.seed);
  const CellQueries cq = CellQueries::inside (g, samples);
  const std::size_t nq = cq.cell_base.size ();
  if (nq == 0)
    throw std::invalid_argument ("no query falls inside the grid field's box");
  rep.training_points = boundary.rows ();
  rep.num_queries = nq;
  rep.num_uniform_queries = cq.uniform;
  rep.point_spacing = samples.spacing;
  rep.lambda_scc = o.use_scc ? o.sccWeight (samples.spacing) : 0.0;
  rep.sampling_s = secondsSince (t_sampling);

  const auto off = cornerOffsets (g);
  const std::ptrdiff_t step[3] = {1, g.dims[0], std::ptrdiff_t (g.dims[0]) * g.dims[1]};
  const float h = float (g.cell);
  std::vector<float> grad (g.nodes (), 0.f);
  std::vector<int> stamp (g.nodes (), -1);
  std::vector<std::size_t> touched;
  SparseAdam adam (g.nodes (), o.adam_beta1, o.adam_beta2);
  BatchSelector batches (std::int64_t (nq), o, o.seed + 1);
  LearningRateSchedule schedule (o);
  std::vector<std::int64_t> idx;
  TrainingProgress prog;
  prog.iterations = o.iterations;
  const auto t_train = Clock::now ();
  for (int it = 0; it < schedule.end (); ++it)
  {
    const double lr = schedule.rate (it);
    batches.next (idx);
    // In grid order: the 8 corners and their Laplacian neighbours of consecutive queries then share cache lines (the
    // sacrum's 8 M-node grid: 12.9 → 10.4 ms a step). Only the order in which gradients are summed changes.
    std::sort (idx.begin (), idx.end (),
               [&] (std::int64_t a, std::int64_t b) { return cq.cell_base[a] < cq.cell_base[b]; });
    touched.clear ();
    auto touch = [&] (std::size_t node) {
      if (stamp[node] != it)
      {
        stamp[node] = it;
        touched.push_back (node);
      }
    };
    const float scale = 1.f / float (idx.size ());
    double pull_sum = 0, scc_sum = 0, smooth_sum = 0;
    std::size_t used = 0;
    for (const std::int64_t b : idx)
    {
      const std::size_t base = cq.cell_base[b];
      float c[8], dc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
      for (int k = 0; k < 8; ++k)
        c[k] = g.values[base + off[k]];
      const float *u = &cq.local[3 * b], *q = &cq.qt[6 * b], *t = q + 3;
      double pull, scc;
      if (!queryLossGradient (c, u, h, q, t, o.squared_pull, rep.lambda_scc, scale, dc, pull, scc))
        continue;
      ++used;
      pull_sum += pull;
      scc_sum += scc;
      const int ijk0[3] = {int (base % g.dims[0]), int ((base / g.dims[0]) % g.dims[1]), int (base / step[2])};
      float weight[8];
      if (o.lambda_smooth > 0)
        cornerWeights (u, h, weight);
      for (int k = 0; k < 8; ++k)
      {
        const std::size_t node = base + off[k];
        touch (node);
        grad[node] += dc[k];
        if (o.lambda_smooth <= 0)
          continue;
        // Smoothness at this corner, weighted by its trilinear weight: (∇²s · cell)², the 6-neighbour Laplacian
        // with the border mirrored; its gradient reaches the corner and its neighbours.
        const int ijk[3] = {ijk0[0] + (k & 1), ijk0[1] + ((k >> 1) & 1), ijk0[2] + (k >> 2)};
        std::size_t nb[6];
        int m = 0;
        for (int a = 0; a < 3; ++a)
          for (int sgn = -1; sgn <= 1; sgn += 2)
          {
            const int x = ijk[a] + sgn;
            nb[m++] = (x < 0 || x >= g.dims[a]) ? node - sgn * step[a] : node + sgn * step[a];
          }
        float lap = -6.f * g.values[node];
        for (int i = 0; i < 6; ++i)
          lap += g.values[nb[i]];
        lap /= h;
        const float w = weight[k];
        smooth_sum += w * lap * lap;
        const float coef = float (o.lambda_smooth) * scale * w * 2.f * lap / h;
        grad[node] -= 6.f * coef;
        for (int i = 0; i < 6; ++i)
        {
          touch (nb[i]);
          grad[nb[i]] += coef;
        }
      }
    }
    adam.step (g.values, grad, touched, lr, it + 1);

    const double inv = used ? 1.0 / double (used) : 0.0;
    prog.loss_pull = pull_sum * inv;
    prog.loss_scc = o.use_scc ? scc_sum * inv : 0.0;
    prog.loss_adv = prog.loss_disc = 0;
    prog.loss_total = prog.loss_pull + rep.lambda_scc * prog.loss_scc +
                      o.lambda_smooth * smooth_sum / double (idx.size ());
    prog.learning_rate = lr;
    if (!finishStep (it, schedule, prog, rep, callback, callback_interval, t_train))
      break;
  }
  prog.elapsed_s = secondsSince (t_train);
  rep.last = prog;
  rep.training_s = prog.elapsed_s;
  return g;
}

} // namespace detail
} // namespace pcl_neural_sdf
