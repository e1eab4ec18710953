#include <pcl_neural_sdf/evaluation/surface_distance.h>

#include "mesh/point_index.h"
#include "mesh/vtk_poly_data.h"
#include <pcl_neural_sdf/io/atomic_file.h>

#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <vtkCellArray.h>
#include <vtkGenericCell.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkStaticCellLocator.h>

#include <Eigen/Geometry>

#include <array>
#include <memory>
#include <cstdio>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
double
percentile (Eigen::VectorXd v, double q)
{
  if (v.size () == 0)
    return 0;
  const Eigen::Index k = std::min<Eigen::Index> (v.size () - 1, Eigen::Index (std::ceil (q * v.size ())) - 1);
  std::nth_element (v.data (), v.data () + std::max<Eigen::Index> (0, k), v.data () + v.size ());
  return v[std::max<Eigen::Index> (0, k)];
}

/** Distance to the nearest sample of each query (the kd-tree built once per surface and reused by every query
  * set), and its index. */
Eigen::VectorXd
nearestDistances (const detail::PointIndex &index, const PointMatrix &queries, std::vector<int> *indices = nullptr)
{
  std::vector<float> dist;
  std::vector<int> idx = index.nearest (queries, &dist);
  if (indices)
    *indices = std::move (idx);
  return Eigen::Map<const Eigen::VectorXf> (dist.data (), Eigen::Index (dist.size ())).cast<double> ();
}

/** Nearest distances from the kept points of A to the kept points of B, exact, reusing the full search: when a
  * point's nearest in all of B is kept it is also its nearest among the kept; only the others (≈ 1 − keep of them)
  * are searched, among the kept points. (Measured slower: taking the first kept of their 8 nearest in all of B.) */
Eigen::VectorXd
keptDistances (const PointMatrix &a, const PointMatrix &b, const Eigen::VectorXd &full_d, const std::vector<int> &full_idx,
               const std::vector<Eigen::Index> &ka, const std::vector<Eigen::Index> &kb)
{
  std::vector<char> b_kept (b.rows (), 0);
  for (auto j : kb)
    b_kept[j] = 1;
  Eigen::VectorXd d (ka.size ());
  std::vector<Eigen::Index> misses;
  for (std::size_t i = 0; i < ka.size (); ++i)
  {
    if (b_kept[full_idx[ka[i]]])
      d[i] = full_d[ka[i]];
    else
      misses.push_back (Eigen::Index (i));
  }
  if (misses.empty ())
    return d;
  PointMatrix q (misses.size (), 3), sb (kb.size (), 3);
  for (std::size_t m = 0; m < misses.size (); ++m)
    q.row (m) = a.row (ka[misses[m]]);
  for (std::size_t j = 0; j < kb.size (); ++j)
    sb.row (j) = b.row (kb[j]);
  const Eigen::VectorXd dm = nearestDistances (detail::PointIndex (sb), q);
  for (std::size_t m = 0; m < misses.size (); ++m)
    d[misses[m]] = dm[m];
  return d;
}

Eigen::VectorXd
subset (const Eigen::VectorXd &v, const std::vector<Eigen::Index> &idx)
{
  Eigen::VectorXd out (idx.size ());
  for (std::size_t i = 0; i < idx.size (); ++i)
    out[i] = v[idx[i]];
  return out;
}

/** The rows in Morton (Z-curve) order of a 2¹⁰ grid over their box. The samples are a set, so their order is free;
  * in this order consecutive queries visit the same kd-tree leaves and triangles (cache-resident). Measured on the
  * 10⁶ × 10⁶ comparison: see docs/benchmarks.md. */
PointMatrix
spatiallyOrdered (const PointMatrix &m)
{
  if (m.rows () < 2)
    return m;
  const Eigen::RowVector3f lo = m.colwise ().minCoeff (), hi = m.colwise ().maxCoeff ();
  const Eigen::RowVector3f scale = (1023.0f / (hi - lo).array ().max (1e-12f)).matrix ();
  auto spread = [] (std::uint64_t x) {  // 10 bits → every third bit
    x &= 0x3ff;
    x = (x | (x << 16)) & 0x30000ff;
    x = (x | (x << 8)) & 0x300f00f;
    x = (x | (x << 4)) & 0x30c30c3;
    x = (x | (x << 2)) & 0x9249249;
    return x;
  };
  std::vector<std::pair<std::uint64_t, Eigen::Index>> keys (m.rows ());
  for (Eigen::Index i = 0; i < m.rows (); ++i)
  {
    const Eigen::RowVector3f c = (m.row (i) - lo).cwiseProduct (scale);
    keys[i] = {spread (std::uint64_t (c[0])) | (spread (std::uint64_t (c[1])) << 1) | (spread (std::uint64_t (c[2])) << 2), i};
  }
  std::sort (keys.begin (), keys.end ());
  PointMatrix out (m.rows (), 3);
  for (Eigen::Index i = 0; i < m.rows (); ++i)
    out.row (i) = m.row (keys[i].second);
  return out;
}

} // namespace

PointMatrix
sampleSurface (const pcl::PolygonMesh &mesh, std::size_t n, std::uint64_t seed)
{
  return sampleSurface (TriangleMesh::fromPolygonMesh (mesh, true), n, seed);
}

PointMatrix
sampleSurface (const TriangleMesh &mesh, std::size_t n, std::uint64_t seed)
{
  const auto &v = mesh.vertices;
  if (mesh.faces.empty ())
  {
    PointMatrix m (v.size (), 3);
    for (std::size_t i = 0; i < v.size (); ++i)
      m.row (i) << v[i].x, v[i].y, v[i].z;
    return m;
  }
  std::vector<double> cum (mesh.faces.size ());
  double total = 0;
  for (std::size_t f = 0; f < mesh.faces.size (); ++f)
  {
    const auto &t = mesh.faces[f];
    const Eigen::Vector3d a = v[t[0]].getVector3fMap ().cast<double> (), b = v[t[1]].getVector3fMap ().cast<double> (),
                          c = v[t[2]].getVector3fMap ().cast<double> ();
    total += 0.5 * (b - a).cross (c - a).norm ();
    cum[f] = total;
  }
  if (!(total > 0))
    throw std::invalid_argument ("the mesh has zero area");
  std::mt19937_64 rng (seed);
  std::uniform_real_distribution<double> u (0.0, 1.0);
  PointMatrix out (n, 3);
  for (std::size_t i = 0; i < n; ++i)
  {
    const std::size_t f = std::min<std::size_t> (std::lower_bound (cum.begin (), cum.end (), u (rng) * total) - cum.begin (), cum.size () - 1);
    const auto &t = mesh.faces[f];
    double r1 = std::sqrt (u (rng)), r2 = u (rng);
    const Eigen::Vector3d p = (1 - r1) * v[t[0]].getVector3fMap ().cast<double> () +
                              r1 * (1 - r2) * v[t[1]].getVector3fMap ().cast<double> () +
                              r1 * r2 * v[t[2]].getVector3fMap ().cast<double> ();
    out.row (i) = p.transpose ().cast<float> ();
  }
  return spatiallyOrdered (out);
}

/** Exact point-to-triangle distance (Ericson, Real-Time Collision Detection, 5.1.5). */
double
pointTriangleDistance (const Eigen::Vector3d &p, const Eigen::Vector3d &a, const Eigen::Vector3d &b, const Eigen::Vector3d &c)
{
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot (ap), d2 = ac.dot (ap);
  if (d1 <= 0 && d2 <= 0)
    return ap.norm ();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot (bp), d4 = ac.dot (bp);
  if (d3 >= 0 && d4 <= d3)
    return bp.norm ();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0)
    return (p - (a + d1 / (d1 - d3) * ab)).norm ();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot (cp), d6 = ac.dot (cp);
  if (d6 >= 0 && d5 <= d6)
    return cp.norm ();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0)
    return (p - (a + d2 / (d2 - d6) * ac)).norm ();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm ();
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm ();
}

struct PointToSurfaceDistance::Impl
{
  std::vector<Eigen::Vector3d> v;
  std::vector<std::array<int, 3>> tris;
  /** Triangles binned by their bounding boxes on a uniform grid (CSR: cell → triangles), for bounded queries. */
  Eigen::Vector3d lo;
  double cell = 1;
  std::array<int, 3> dims{1, 1, 1};
  std::vector<std::uint32_t> cell_start, cell_tris;
  std::vector<Eigen::AlignedBox3d> boxes;
  vtkSmartPointer<vtkPolyData> poly;
  vtkSmartPointer<vtkStaticCellLocator> locator;  ///< for points without a bound, or with a far one

  std::array<int, 3> cellOf (const Eigen::Vector3d &p) const
  {
    std::array<int, 3> c;
    for (int k = 0; k < 3; ++k)
      c[k] = std::clamp (int (std::floor ((p[k] - lo[k]) / cell)), 0, dims[k] - 1);
    return c;
  }
  std::size_t index (int x, int y, int z) const { return (std::size_t (z) * dims[1] + y) * dims[0] + x; }
};

PointToSurfaceDistance::PointToSurfaceDistance (const pcl::PolygonMesh &mesh)
  : PointToSurfaceDistance (TriangleMesh::fromPolygonMesh (mesh))
{
}

PointToSurfaceDistance::PointToSurfaceDistance (const TriangleMesh &mesh) : impl_ (new Impl)
{
  Impl &m = *impl_;
  m.v.resize (mesh.vertices.size ());
  for (std::size_t i = 0; i < m.v.size (); ++i)
    m.v[i] = mesh.vertex (i);
  Eigen::AlignedBox3d all;
  double mean_size = 0;
  for (const auto &t : mesh.faces)
  {
    const std::array<int, 3> tri{int (t[0]), int (t[1]), int (t[2])};
    Eigen::AlignedBox3d b (m.v[tri[0]]);
    b.extend (m.v[tri[1]]).extend (m.v[tri[2]]);
    mean_size += b.sizes ().maxCoeff () / mesh.faces.size ();
    all.extend (b);
    m.tris.push_back (tri);
    m.boxes.push_back (b);
  }
  // Cells about twice the typical triangle, at most 2²⁴ of them.
  const Eigen::Vector3d extent = all.sizes ().cwiseMax (1e-9);
  m.cell = std::max ({2 * mean_size, 1e-9, std::cbrt (extent.prod () / double (1 << 24))});
  m.lo = all.min ();
  for (int k = 0; k < 3; ++k)
    m.dims[k] = std::max (1, int (std::ceil (extent[k] / m.cell)));
  const std::size_t ncells = std::size_t (m.dims[0]) * m.dims[1] * m.dims[2];
  m.cell_start.assign (ncells + 1, 0);
  for (int pass = 0; pass < 2; ++pass)
  {
    std::vector<std::uint32_t> fill;
    if (pass == 1)
    {
      for (std::size_t c = 0; c < ncells; ++c)
        m.cell_start[c + 1] += m.cell_start[c];
      m.cell_tris.resize (m.cell_start[ncells]);
      fill.assign (m.cell_start.begin (), m.cell_start.end () - 1);
    }
    for (std::uint32_t f = 0; f < m.tris.size (); ++f)
    {
      const auto c0 = m.cellOf (m.boxes[f].min ()), c1 = m.cellOf (m.boxes[f].max ());
      for (int z = c0[2]; z <= c1[2]; ++z)
        for (int y = c0[1]; y <= c1[1]; ++y)
          for (int x = c0[0]; x <= c1[0]; ++x)
          {
            if (pass == 0)
              ++m.cell_start[m.index (x, y, z) + 1];
            else
              m.cell_tris[fill[m.index (x, y, z)]++] = f;
          }
    }
  }
  m.poly = detail::toVtkPolyData (mesh);
  m.locator = vtkSmartPointer<vtkStaticCellLocator>::New ();
  m.locator->SetDataSet (m.poly);
  m.locator->BuildLocator ();
}

PointToSurfaceDistance::~PointToSurfaceDistance () { delete impl_; }

Eigen::VectorXd
vertexDistances (const pcl::PolygonMesh &mesh, const pcl::PolygonMesh &reference)
{
  const TriangleMesh m = TriangleMesh::fromPolygonMesh (mesh);
  PointMatrix v (m.vertices.size (), 3);
  for (std::size_t i = 0; i < m.vertices.size (); ++i)
    v.row (i) << m.vertices[i].x, m.vertices[i].y, m.vertices[i].z;
  return PointToSurfaceDistance (reference).distances (v);
}

Eigen::VectorXd
PointToSurfaceDistance::distances (const PointMatrix &points, const Eigen::VectorXd *upper_bounds) const
{
  const Impl &m = *impl_;
  Eigen::VectorXd d (points.rows ());
  const Eigen::Index n = points.rows ();
#pragma omp parallel
  {
    auto cell = vtkSmartPointer<vtkGenericCell>::New ();
    std::vector<std::uint32_t> stamp (m.tris.size (), 0);  // dedupes triangles that span several cells
    std::uint32_t query_id = 0;
#pragma omp for schedule(dynamic, 1024)
    for (Eigen::Index i = 0; i < n; ++i)
    {
      const Eigen::Vector3d p = points.row (i).transpose ().cast<double> ();
      if (upper_bounds)
      {
        // With a bound D (the distance to a point of this surface), the closest point lies on a triangle whose box
        // is within D: the grid cells of the box p ± D hold them all; exact point-to-triangle tests finish the job.
        // Measured on the 10⁶ × 10⁶ comparison: docs/benchmarks.md (VTK's locator alone: GetCell-bound, slower).
        const double bound = (*upper_bounds)[i] * (1 + 1e-6) + 1e-6;
        const auto c0 = m.cellOf (p - Eigen::Vector3d::Constant (bound)), c1 = m.cellOf (p + Eigen::Vector3d::Constant (bound));
        if (std::size_t (c1[0] - c0[0] + 1) * (c1[1] - c0[1] + 1) * (c1[2] - c0[2] + 1) <= 512)
        {
          if (++query_id == 0)  // wrapped: reset the stamps
          {
            std::fill (stamp.begin (), stamp.end (), 0);
            query_id = 1;
          }
          double best = bound, best2 = bound * bound;
          for (int z = c0[2]; z <= c1[2]; ++z)
            for (int y = c0[1]; y <= c1[1]; ++y)
              for (int x = c0[0]; x <= c1[0]; ++x)
              {
                const std::size_t c = m.index (x, y, z);
                for (std::uint32_t k = m.cell_start[c]; k < m.cell_start[c + 1]; ++k)
                {
                  const std::uint32_t f = m.cell_tris[k];
                  if (stamp[f] == query_id || m.boxes[f].squaredExteriorDistance (p) > best2)
                    continue;
                  stamp[f] = query_id;
                  const auto &tri = m.tris[f];
                  const double dt = pointTriangleDistance (p, m.v[tri[0]], m.v[tri[1]], m.v[tri[2]]);
                  if (dt < best)
                  {
                    best = dt;
                    best2 = dt * dt;
                  }
                }
              }
          d[i] = best;
          continue;
        }
      }
      double x[3] = {p[0], p[1], p[2]}, closest[3], d2 = 0;
      vtkIdType cell_id;
      int sub_id;
      m.locator->FindClosestPoint (x, closest, cell, cell_id, sub_id, d2);
      d[i] = std::sqrt (d2);
    }
  }
  return d;
}

void
PointToSurfaceDistance::closestPoints (const Eigen::MatrixX3d &points, Eigen::MatrixX3d &closest, Eigen::MatrixX3d &normals) const
{
  const Impl &m = *impl_;
  closest.resize (points.rows (), 3);
  normals.resize (points.rows (), 3);
  const Eigen::Index n = points.rows ();
#pragma omp parallel
  {
    auto cell = vtkSmartPointer<vtkGenericCell>::New ();
#pragma omp for schedule(dynamic, 256)
    for (Eigen::Index i = 0; i < n; ++i)
    {
      double x[3] = {points (i, 0), points (i, 1), points (i, 2)}, c[3], d2 = 0;
      vtkIdType cell_id = -1;
      int sub_id;
      m.locator->FindClosestPoint (x, c, cell, cell_id, sub_id, d2);
      closest.row (i) << c[0], c[1], c[2];
      // Where the closest point is on an edge or a vertex, several triangles are as close and VTK's locator (its cell
      // order comes from a parallel sort) names any of them, so the fit's tangent plane changed from run to run: the
      // normal is the mean of the unit normals of all of them (the mesh's pseudo-normal there), summed in index order.
      const Eigen::Vector3d p (x[0], x[1], x[2]);
      const double tie = std::sqrt (d2) * (1 + 1e-9) + 1e-12;
      const auto cxyz = m.cellOf (Eigen::Vector3d (c[0], c[1], c[2]));
      const std::size_t cc = m.index (cxyz[0], cxyz[1], cxyz[2]);
      Eigen::Vector3d nrm = Eigen::Vector3d::Zero ();
      for (std::uint32_t k = m.cell_start[cc]; k < m.cell_start[cc + 1]; ++k)
      {
        const auto &t = m.tris[m.cell_tris[k]];
        if (pointTriangleDistance (p, m.v[t[0]], m.v[t[1]], m.v[t[2]]) > tie)
          continue;
        const Eigen::Vector3d fn = (m.v[t[1]] - m.v[t[0]]).cross (m.v[t[2]] - m.v[t[0]]);
        if (fn.norm () > 0)
          nrm += fn.normalized ();
      }
      if (nrm.norm () == 0 && cell_id >= 0 && std::size_t (cell_id) < m.tris.size ())  // not found in the cell: VTK's
      {
        const auto &t = m.tris[std::size_t (cell_id)];
        nrm = (m.v[t[1]] - m.v[t[0]]).cross (m.v[t[2]] - m.v[t[0]]);
      }
      const double len = nrm.norm ();
      nrm = len > 0 ? Eigen::Vector3d (nrm / len) : Eigen::Vector3d::Zero ();
      normals.row (i) = nrm.transpose ();
    }
  }
}

SurfaceDistanceMetrics
metricsFromDistances (const Eigen::VectorXd &p2g, const Eigen::VectorXd &g2p, const Eigen::VectorXd &p2g_s,
                      const Eigen::VectorXd &g2p_s)
{
  SurfaceDistanceMetrics m;
  m.accuracy = p2g.mean ();
  m.completeness = g2p.mean ();
  m.cd_l1 = 0.5 * (m.accuracy + m.completeness);
  m.cd_l2 = 0.5 * (p2g.squaredNorm () / p2g.size () + g2p.squaredNorm () / g2p.size ());
  m.cd_l2_root = std::sqrt (m.cd_l2);
  m.hausdorff = std::max (p2g.maxCoeff (), g2p.maxCoeff ());
  m.hd95 = std::max (percentile (p2g, 0.95), percentile (g2p, 0.95));
  m.accuracy_exact = p2g_s.mean ();
  m.completeness_exact = g2p_s.mean ();
  m.aad = 0.5 * (m.accuracy_exact + m.completeness_exact);
  return m;
}

SurfaceDistanceReport
compareSurfaces (const pcl::PolygonMesh &pred, const pcl::PolygonMesh &gt, const SurfaceDistanceOptions &o)
{
  const TriangleMesh pred_mesh = TriangleMesh::fromPolygonMesh (pred), gt_mesh = TriangleMesh::fromPolygonMesh (gt);
  if (o.samples < 10 || !(o.keep_fraction > 0 && o.keep_fraction <= 1) || o.repeats < 1)
    throw std::invalid_argument ("distance options: samples >= 10, keep fraction in (0, 1], repeats >= 1");
  const PointMatrix a = sampleSurface (pred_mesh, o.samples, o.seed), b = sampleSurface (gt_mesh, o.samples, o.seed + 1);
  SurfaceDistanceReport r;
  std::vector<int> ia_nn, ib_nn;
  const detail::PointIndex a_index (a), b_index (b);
  const Eigen::VectorXd d_ab = nearestDistances (b_index, a, &ia_nn), d_ba = nearestDistances (a_index, b, &ib_nn);
  // The nearest sample lies on the other surface, so its distance bounds the exact point-to-surface distance.
  const PointToSurfaceDistance to_gt (gt_mesh), to_pred (pred_mesh);
  const Eigen::VectorXd a_s = to_gt.distances (a, &d_ab), b_s = to_pred.distances (b, &d_ba);
  r.full = metricsFromDistances (d_ab, d_ba, a_s, b_s);
  std::mt19937_64 rng (o.seed + 2);
  std::vector<SurfaceDistanceMetrics> runs;
  const std::size_t keep = std::max<std::size_t> (1, std::size_t (o.keep_fraction * o.samples));
  std::vector<Eigen::Index> ia (a.rows ()), ib (b.rows ());
  for (int rep = 0; rep < o.repeats; ++rep)
  {
    std::iota (ia.begin (), ia.end (), 0);
    std::iota (ib.begin (), ib.end (), 0);
    std::shuffle (ia.begin (), ia.end (), rng);
    std::shuffle (ib.begin (), ib.end (), rng);
    const std::vector<Eigen::Index> ka (ia.begin (), ia.begin () + keep), kb (ib.begin (), ib.begin () + keep);
    runs.push_back (metricsFromDistances (keptDistances (a, b, d_ab, ia_nn, ka, kb), keptDistances (b, a, d_ba, ib_nn, kb, ka),
                                          subset (a_s, ka), subset (b_s, kb)));
  }
  auto stat = [&] (double SurfaceDistanceMetrics::*f, double &mean, double &sd) {
    mean = 0;
    for (const auto &m : runs)
      mean += m.*f / runs.size ();
    sd = 0;
    for (const auto &m : runs)
      sd += (m.*f - mean) * (m.*f - mean);
    sd = runs.size () > 1 ? std::sqrt (sd / (runs.size () - 1)) : 0.0;
  };
  for (auto f : {&SurfaceDistanceMetrics::cd_l1, &SurfaceDistanceMetrics::cd_l2, &SurfaceDistanceMetrics::cd_l2_root,
                 &SurfaceDistanceMetrics::hausdorff, &SurfaceDistanceMetrics::hd95, &SurfaceDistanceMetrics::aad,
                 &SurfaceDistanceMetrics::accuracy, &SurfaceDistanceMetrics::completeness,
                 &SurfaceDistanceMetrics::accuracy_exact, &SurfaceDistanceMetrics::completeness_exact})
    stat (f, r.mean.*f, r.stddev.*f);

  const auto &v = pred_mesh.vertices;
  PointMatrix pv (v.size (), 3);
  for (std::size_t i = 0; i < v.size (); ++i)
    pv.row (i) << v[i].x, v[i].y, v[i].z;
  const Eigen::VectorXd pv_bound = nearestDistances (b_index, pv);  // a sample of gt bounds each vertex's distance
  r.pred_vertex_distance = to_gt.distances (pv, &pv_bound);
  return r;
}
} // namespace pcl_neural_sdf
