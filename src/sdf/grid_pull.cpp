#include "sdf/grid_pull.h"
#include "sdf/training_schedule.h"

#include <pcl_neural_sdf/sdf/query_sampling.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include <omp.h>

namespace pcl_neural_sdf
{
namespace detail
{
namespace
{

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

/** The nodes training can change, numbered in node order: each query's 8 cell corners and (smoothness) their 6
  * neighbours, the border mirrored. Training works on these alone — their values, gradient, Adam moments and step
  * stamps, and each query's 56 slot numbers — and writes the values back into the grid at the end: compact arrays
  * walked forwards by a batch sorted by cell, instead of lookups across the box (a 240 mm bone's lattice is 56 M
  * nodes, 224 MB a grid; the step spent most of its time waiting on memory). */
struct TrainableNodes
{
  static constexpr int kSlots = 8 + 8 * 6;  ///< per query: corner k, then its neighbours −x +x −y +y −z +z

  TrainableNodes (const SdfGrid &g, const CellQueries &cq)
  {
    std::vector<std::int32_t> slot = largeVector<std::int32_t> (g.nodes (), -1);
    const std::ptrdiff_t step[3] = {1, g.dims[0], std::ptrdiff_t (g.dims[0]) * g.dims[1]};
    const auto off = cornerOffsets (g);
    const auto queryNodes = [&] (std::size_t base, std::size_t out[kSlots]) {
      const int ijk0[3] = {int (base % g.dims[0]), int ((base / g.dims[0]) % g.dims[1]), int (base / step[2])};
      for (int k = 0; k < 8; ++k)
      {
        const std::size_t node = base + off[k];
        out[k] = node;
        const int ijk[3] = {ijk0[0] + (k & 1), ijk0[1] + ((k >> 1) & 1), ijk0[2] + (k >> 2)};
        int m = 0;
        for (int a = 0; a < 3; ++a)
          for (int sgn = -1; sgn <= 1; sgn += 2)
          {
            const int x = ijk[a] + sgn;
            out[8 + 6 * k + m++] = (x < 0 || x >= g.dims[a]) ? node - sgn * step[a] : node + sgn * step[a];
          }
      }
    };
    std::size_t nodes[kSlots];
    for (const std::size_t base : cq.cell_base)
    {
      queryNodes (base, nodes);
      for (const std::size_t node : nodes)
        slot[node] = 0;
    }
    for (std::size_t node = 0; node < slot.size (); ++node)
      if (slot[node] >= 0)
      {
        if (node_of.size () >= std::size_t (std::numeric_limits<std::int32_t>::max ()))
          throw std::invalid_argument ("the grid field's queries touch more than 2^31 nodes");
        slot[node] = std::int32_t (node_of.size ());
        node_of.push_back (node);
      }
    query_slots.resize (cq.cell_base.size () * kSlots);
    for (std::size_t q = 0; q < cq.cell_base.size (); ++q)
    {
      queryNodes (cq.cell_base[q], nodes);
      for (int i = 0; i < kSlots; ++i)
        query_slots[q * kSlots + std::size_t (i)] = slot[nodes[i]];
    }
    value.resize (node_of.size ());
    for (std::size_t s = 0; s < node_of.size (); ++s)
      value[s] = g.values[node_of[s]];
  }

  /** The trained values into the grid. */
  void writeBack (SdfGrid &g) const
  {
    for (std::size_t s = 0; s < node_of.size (); ++s)
      g.values[node_of[s]] = value[s];
  }

  std::vector<std::size_t> node_of;         ///< per number: the node
  std::vector<std::int32_t> query_slots;    ///< kSlots per query
  std::vector<float> value;                 ///< per number
};

/** Sparse Adam over the nodes a step touched (LibTorch's SparseAdam: moments of untouched nodes stay as they are). */
struct SparseAdam
{
  SparseAdam (std::size_t slots, double b1, double b2) : m (slots, 0.f), v (slots, 0.f), beta1 (b1), beta2 (b2) {}
  /** values, grad and touched are per slot. */
  void step (std::vector<float> &values, std::vector<float> &grad, const std::vector<std::int32_t> &touched, double lr,
             int t, int threads)
  {
    const double bc1 = 1 - std::pow (beta1, t), bc2 = 1 - std::pow (beta2, t);
    const float b1 = float (beta1), b2 = float (beta2), step_size = float (lr / bc1), inv_bc2 = float (1 / bc2);
    // Each slot on its own: any split over threads gives the same values.
#pragma omp parallel for schedule(static) num_threads(threads)
    for (std::ptrdiff_t i = 0; i < std::ptrdiff_t (touched.size ()); ++i)
    {
      const std::int32_t slot = touched[std::size_t (i)];
      const float gr = grad[slot];
      m[slot] = b1 * m[slot] + (1 - b1) * gr;
      v[slot] = b2 * v[slot] + (1 - b2) * gr * gr;
      values[slot] -= step_size * m[slot] / (std::sqrt (v[slot] * inv_bc2) + 1e-8f);
      grad[slot] = 0;
    }
  }
  std::vector<float> m, v;
  double beta1, beta2;
};
} // namespace

float
SdfGrid::sample (const float *p, float *gradient) const
{
  if (!gradient)
    return value (p);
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

namespace
{
/** One step's gradient of the pull loss, SCC and smoothness with respect to the trainable nodes' values, summed into
  * `grad` over the batch's queries; `touched` lists the slots that got a share (what sparse Adam updates). */
class GridGradient
{
public:
  GridGradient (const SdfGrid &g, const CellQueries &cq, const TrainableNodes &nodes, const SdfOptions &o,
                double lambda_scc)
    : grad (nodes.node_of.size (), 0.f), g_ (g), cq_ (cq), nodes_ (nodes), o_ (o), lambda_scc_ (lambda_scc),
      h_ (float (g.cell)), stamp_ (nodes.node_of.size (), -1)
  {
  }

  /** Clears the step's touched list; iteration `it` stamps the slots it touches. */
  void begin (int it, float scale)
  {
    it_ = it;
    scale_ = scale;
    touched.clear ();
    pull_sum = scc_sum = smooth_sum = 0;
    used = 0;
  }

  /** The batch's shares (idx sorted by cell), summed into grad. Each query's share (nothing where the field's gradient
    * vanishes in its cell) is worked out on all threads; then each thread adds into the slots of its own stretch,
    * taking the queries in the batch's order: every slot gets the same terms in the same order whatever the threads
    * (the values are only read until the step). */
  void addBatch (const std::vector<std::int64_t> &idx, int threads)
  {
    const bool smooth = o_.grid.lambda_smooth > 0;
    const std::size_t n = idx.size ();
    // One thread takes each query's share and adds it at once; several work the shares out first, then add them
    // in stretches (below).
    const int parts = int (std::max<std::size_t> (1, std::min<std::size_t> (std::size_t (threads), n)));
    if (parts == 1)
    {
      Share sh;
      for (const std::int64_t b : idx)
      {
        share (b, smooth, sh);
        if (sh.used)
        {
          sum (sh, smooth);
          add (sh, b, smooth, 0, std::int32_t (nodes_.node_of.size ()), touched);
        }
      }
      return;
    }
    shares_.resize (n);
#pragma omp parallel for schedule(static) num_threads(threads)
    for (std::ptrdiff_t p = 0; p < std::ptrdiff_t (n); ++p)
      share (idx[std::size_t (p)], smooth, shares_[std::size_t (p)]);
    for (const Share &sh : shares_)
      if (sh.used)
        sum (sh, smooth);
    // Stretches of the box cut at the batch's quantiles, as slots (numbered in node order); a query's corners and
    // their neighbours lie within nodes [base − dz, base + 2dz + dy + 1].
    const std::size_t dy = std::size_t (g_.dims[0]), dz = dy * std::size_t (g_.dims[1]);
    std::vector<std::size_t> cut (std::size_t (parts) + 1, 0), slot_cut (std::size_t (parts) + 1, 0);
    cut[std::size_t (parts)] = g_.values.size ();
    slot_cut[std::size_t (parts)] = nodes_.node_of.size ();
    for (int t = 1; t < parts; ++t)
    {
      cut[std::size_t (t)] = cq_.cell_base[idx[n * std::size_t (t) / std::size_t (parts)]];
      slot_cut[std::size_t (t)] = std::size_t (std::lower_bound (nodes_.node_of.begin (), nodes_.node_of.end (), cut[std::size_t (t)]) -
                                               nodes_.node_of.begin ());
    }
    const std::size_t below = dz, above = 2 * dz + dy + 1;
    touched_parts_.resize (std::size_t (parts));
#pragma omp parallel for schedule(static, 1) num_threads(parts)
    for (int t = 0; t < parts; ++t)
    {
      const std::size_t lo = cut[std::size_t (t)], hi = cut[std::size_t (t) + 1];
      std::vector<std::int32_t> &mine = touched_parts_[std::size_t (t)];
      mine.clear ();
      const auto first = std::lower_bound (idx.begin (), idx.end (), lo, [&] (std::int64_t b, std::size_t v) {
        return cq_.cell_base[b] + above < v;
      });
      for (auto it = first; it != idx.end () && cq_.cell_base[*it] < hi + below; ++it)
      {
        const Share &sh = shares_[std::size_t (it - idx.begin ())];
        if (sh.used)
          add (sh, *it, smooth, std::int32_t (slot_cut[std::size_t (t)]), std::int32_t (slot_cut[std::size_t (t) + 1]), mine);
      }
    }
    for (const std::vector<std::int32_t> &mine : touched_parts_)
      touched.insert (touched.end (), mine.begin (), mine.end ());
  }

  std::vector<float> grad;            ///< per slot (TrainableNodes)
  std::vector<std::int32_t> touched;  ///< slots
  double pull_sum = 0, scc_sum = 0, smooth_sum = 0;
  std::size_t used = 0;

private:
  /** The slot, put on `list` the first time a step reaches it. */
  std::int32_t touch (std::int32_t slot, std::vector<std::int32_t> &list)
  {
    if (stamp_[std::size_t (slot)] != it_)
    {
      stamp_[std::size_t (slot)] = it_;
      list.push_back (slot);
    }
    return slot;
  }

  /** What one query adds: the loss terms, ∂/∂corner, and per corner its smoothness term and the coefficient of its
    * Laplacian's gradient. */
  struct Share
  {
    bool used = false;
    double pull = 0, scc = 0;
    float dc[8], smooth[8], coef[8];
  };

  /** The step's loss sums, in the batch's order. */
  void sum (const Share &sh, bool smooth)
  {
    ++used;
    pull_sum += sh.pull;
    scc_sum += sh.scc;
    if (smooth)
      for (int k = 0; k < 8; ++k)
        smooth_sum += sh.smooth[k];
  }

  /** Query b's share added into the slots in [slo, shi), the new ones put on `list`. */
  void add (const Share &sh, std::int64_t b, bool smooth, std::int32_t slo, std::int32_t shi, std::vector<std::int32_t> &list)
  {
    const std::int32_t *slots = &nodes_.query_slots[std::size_t (b) * TrainableNodes::kSlots];
    for (int k = 0; k < 8; ++k)
    {
      const std::int32_t c = slots[k];
      const bool own = c >= slo && c < shi;
      if (own)
        grad[touch (c, list)] += sh.dc[k];
      if (!smooth)
        continue;
      // Smoothness at the corner, (∇²s · cell)² weighted by its trilinear weight: its gradient reaches the corner and
      // its 6 neighbours.
      if (own)
        grad[c] -= 6.f * sh.coef[k];
      for (int i = 0; i < 6; ++i)
      {
        const std::int32_t nb = slots[8 + 6 * k + i];
        if (nb >= slo && nb < shi)
          grad[touch (nb, list)] += sh.coef[k];
      }
    }
  }

  void share (std::int64_t b, bool smooth, Share &sh) const
  {
    const std::int32_t *slots = &nodes_.query_slots[std::size_t (b) * TrainableNodes::kSlots];
    const float *value = nodes_.value.data ();
    float c[8];
    for (int k = 0; k < 8; ++k)
    {
      c[k] = value[slots[k]];
      sh.dc[k] = 0;
    }
    const float *u = &cq_.local[3 * b], *q = &cq_.qt[6 * b], *t = q + 3;
    sh.used = queryLossGradient (c, u, h_, q, t, o_.losses.squared_pull, lambda_scc_, scale_, sh.dc, sh.pull, sh.scc);
    if (!sh.used || !smooth)
      return;
    float weight[8];
    cornerWeights (u, h_, weight);
    for (int k = 0; k < 8; ++k)
    {
      float lap = -6.f * c[k];
      for (int i = 0; i < 6; ++i)
        lap += value[slots[8 + 6 * k + i]];
      lap /= h_;
      const float w = weight[k];
      sh.smooth[k] = w * lap * lap;
      sh.coef[k] = float (o_.grid.lambda_smooth) * scale_ * w * 2.f * lap / h_;
    }
  }

  const SdfGrid &g_;
  const CellQueries &cq_;
  const TrainableNodes &nodes_;
  const SdfOptions &o_;
  double lambda_scc_;
  float h_;
  std::vector<int> stamp_;
  std::vector<Share> shares_;
  std::vector<std::vector<std::int32_t>> touched_parts_;
  int it_ = -1;
  float scale_ = 1;
};
} // namespace

SdfGrid
GridPull::train (const PointMatrix &points, TrainingReport &rep, const ProgressCallback &callback,
                 int callback_interval, const PointMatrix *normals) const
{
  const auto t_sampling = Clock::now ();
  PointMatrix boundary;
  SdfGrid g = initialGrid (points, &boundary, &rep, normals);
  // A cloud of surface points gets its mesh moved onto the points after meshing (MeshingOptions::project): pull steps
  // past GridOptions::surface_iterations did not change that mesh (docs/method.md, "Surface clouds").
  SdfOptions capped = options_;
  if (rep.surfacePoints () && capped.grid.surface_iterations > 0 && capped.schedule.iterations > capped.grid.surface_iterations)
  {
    capped.schedule.iterations = capped.grid.surface_iterations;
    capped.schedule.warmup_iterations = std::min (capped.schedule.warmup_iterations, capped.schedule.iterations / 2);
  }
  const SdfOptions &o = capped;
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
  rep.lambda_scc = o.losses.use_scc ? o.losses.sccWeight (samples.spacing) : 0.0;
  rep.sampling_s = secondsSince (t_sampling);

  const int threads = o.threads > 0 ? o.threads : omp_get_num_procs ();
  TrainableNodes nodes (g, cq);
  GridGradient gradient (g, cq, nodes, o, rep.lambda_scc);
  SparseAdam adam (nodes.node_of.size (), o.schedule.adam_beta1, o.schedule.adam_beta2);
  BatchSelector batches (std::int64_t (nq), o, o.seed + 1);
  LearningRateSchedule schedule (o);
  std::vector<std::int64_t> idx;
  TrainingProgress prog;
  prog.iterations = o.schedule.iterations;
  const auto t_train = Clock::now ();
  for (int it = 0; it < schedule.end (); ++it)
  {
    const double lr = schedule.rate (it);
    batches.next (idx);
    // In grid order: the 8 corners and their Laplacian neighbours of consecutive queries then share cache lines (a
    // large grid's step about a fifth faster). Only the order in which gradients are summed changes.
    std::sort (idx.begin (), idx.end (),
               [&] (std::int64_t a, std::int64_t b) { return cq.cell_base[a] < cq.cell_base[b]; });
    gradient.begin (it, 1.f / float (idx.size ()));
    gradient.addBatch (idx, threads);
    adam.step (nodes.value, gradient.grad, gradient.touched, lr, it + 1, threads);

    const double inv = gradient.used ? 1.0 / double (gradient.used) : 0.0;
    prog.loss_pull = gradient.pull_sum * inv;
    prog.loss_scc = o.losses.use_scc ? gradient.scc_sum * inv : 0.0;
    prog.loss_adv = prog.loss_disc = 0;
    prog.loss_total = prog.loss_pull + rep.lambda_scc * prog.loss_scc +
                      o.grid.lambda_smooth * gradient.smooth_sum / double (idx.size ());
    prog.learning_rate = lr;
    if (!finishStep (it, schedule, prog, rep, callback, callback_interval, t_train))
      break;
  }
  nodes.writeBack (g);
  prog.elapsed_s = secondsSince (t_train);
  rep.last = prog;
  rep.training_s = prog.elapsed_s;
  return g;
}

} // namespace detail
} // namespace pcl_neural_sdf
