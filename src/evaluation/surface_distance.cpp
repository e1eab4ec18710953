#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/sdf/query_sampling.h>

#include "evaluation/vtk_mesh.h"

#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <vtkCellArray.h>
#include <vtkGenericCell.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkStaticCellLocator.h>

#include <flann/flann.hpp>

#include <array>
#include <limits>
#include <memory>
#include <vtkDoubleArray.h>
#include <vtkPointData.h>
#include <vtkXMLPolyDataWriter.h>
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
pcl::PointCloud<pcl::PointXYZ>
vertices (const pcl::PolygonMesh &mesh)
{
  pcl::PointCloud<pcl::PointXYZ> v;
  pcl::fromPCLPointCloud2 (mesh.cloud, v);
  return v;
}

double
percentile (Eigen::VectorXd v, double q)
{
  if (v.size () == 0)
    return 0;
  const Eigen::Index k = std::min<Eigen::Index> (v.size () - 1, Eigen::Index (std::ceil (q * v.size ())) - 1);
  std::nth_element (v.data (), v.data () + std::max<Eigen::Index> (0, k), v.data () + v.size ());
  return v[std::max<Eigen::Index> (0, k)];
}

Eigen::VectorXd
nearestDistances (const PointMatrix &from, const PointMatrix &to, std::vector<int> *indices = nullptr)
{
  const auto idx = nearestNeighbours (to, from);
  Eigen::VectorXd d (from.rows ());
  for (Eigen::Index i = 0; i < from.rows (); ++i)
    d[i] = (from.row (i) - to.row (idx[i])).cast<double> ().norm ();
  if (indices)
    *indices = idx;
  return d;
}

/** Nearest distances from the kept points of A to the kept points of B, reusing the full nearest neighbours: when a
  * point's nearest in all of B is kept it is also its nearest among the kept (exact); only the others are searched. */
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
  if (!misses.empty ())
  {
    PointMatrix q (misses.size (), 3);
    for (std::size_t m = 0; m < misses.size (); ++m)
      q.row (m) = a.row (ka[misses[m]]);
    PointMatrix sb (kb.size (), 3);
    for (std::size_t j = 0; j < kb.size (); ++j)
      sb.row (j) = b.row (kb[j]);
    const Eigen::VectorXd dm = nearestDistances (q, sb);
    for (std::size_t m = 0; m < misses.size (); ++m)
      d[misses[m]] = dm[m];
  }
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

} // namespace

void
checkTriangleMesh (const pcl::PolygonMesh &mesh)
{
  const auto v = vertices (mesh);
  if (v.empty () || mesh.polygons.empty ())
    throw std::invalid_argument ("the mesh is empty (no vertices or no faces)");
  for (const auto &p : v)
    if (!std::isfinite (p.x) || !std::isfinite (p.y) || !std::isfinite (p.z))
      throw std::invalid_argument ("the mesh has a non-finite vertex");
  for (const auto &f : mesh.polygons)
  {
    if (f.vertices.size () != 3)
      throw std::invalid_argument ("the mesh has a face with " + std::to_string (f.vertices.size ()) + " vertices; only triangles are supported");
    for (auto i : f.vertices)
      if (i < 0 || std::size_t (i) >= v.size ())
        throw std::invalid_argument ("a face references vertex " + std::to_string (i) + " of " + std::to_string (v.size ()));
  }
}

PointMatrix
sampleSurface (const pcl::PolygonMesh &mesh, std::size_t n, std::uint64_t seed)
{
  const auto v = vertices (mesh);
  if (mesh.polygons.empty ())
  {
    PointMatrix m (v.size (), 3);
    for (std::size_t i = 0; i < v.size (); ++i)
      m.row (i) << v[i].x, v[i].y, v[i].z;
    return m;
  }
  std::vector<double> cum (mesh.polygons.size ());
  double total = 0;
  for (std::size_t f = 0; f < mesh.polygons.size (); ++f)
  {
    const auto &t = mesh.polygons[f].vertices;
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
    const auto &t = mesh.polygons[f].vertices;
    double r1 = std::sqrt (u (rng)), r2 = u (rng);
    const Eigen::Vector3d p = (1 - r1) * v[t[0]].getVector3fMap ().cast<double> () +
                              r1 * (1 - r2) * v[t[1]].getVector3fMap ().cast<double> () +
                              r1 * r2 * v[t[2]].getVector3fMap ().cast<double> ();
    out.row (i) = p.transpose ().cast<float> ();
  }
  return out;
}

vtkSmartPointer<vtkPolyData>
detail::toVtkPolyData (const pcl::PolygonMesh &mesh)
{
  const auto v = vertices (mesh);
  auto pts = vtkSmartPointer<vtkPoints>::New ();
  pts->SetDataTypeToDouble ();
  for (const auto &p : v)
    pts->InsertNextPoint (p.x, p.y, p.z);
  auto cells = vtkSmartPointer<vtkCellArray>::New ();
  for (const auto &f : mesh.polygons)
  {
    std::vector<vtkIdType> ids (f.vertices.begin (), f.vertices.end ());
    cells->InsertNextCell (vtkIdType (ids.size ()), ids.data ());
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New ();
  poly->SetPoints (pts);
  poly->SetPolys (cells);
  return poly;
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
  double reach = 0;  ///< the largest distance from a triangle's centroid to its points
  PointMatrix centroids;
  std::unique_ptr<flann::Index<flann::L2_Simple<float>>> index;
  vtkSmartPointer<vtkPolyData> poly;
  vtkSmartPointer<vtkStaticCellLocator> locator;  ///< for points without a bound
};

PointToSurfaceDistance::PointToSurfaceDistance (const pcl::PolygonMesh &mesh) : impl_ (new Impl)
{
  const auto pc = vertices (mesh);
  impl_->v.resize (pc.size ());
  for (std::size_t i = 0; i < pc.size (); ++i)
    impl_->v[i] = pc[i].getVector3fMap ().cast<double> ();
  impl_->centroids.resize (mesh.polygons.size (), 3);
  for (std::size_t f = 0; f < mesh.polygons.size (); ++f)
  {
    const auto &t = mesh.polygons[f].vertices;
    const std::array<int, 3> tri{int (t[0]), int (t[1]), int (t[2])};
    const Eigen::Vector3d c = (impl_->v[tri[0]] + impl_->v[tri[1]] + impl_->v[tri[2]]) / 3.0;
    for (int k = 0; k < 3; ++k)
      impl_->reach = std::max (impl_->reach, (impl_->v[tri[k]] - c).norm ());
    impl_->centroids.row (f) = c.transpose ().cast<float> ();
    impl_->tris.push_back (tri);
  }
  impl_->reach = impl_->reach * (1 + 1e-6) + 1e-5;  // float centroids
  flann::Matrix<float> data (impl_->centroids.data (), impl_->centroids.rows (), 3);
  impl_->index.reset (new flann::Index<flann::L2_Simple<float>> (data, flann::KDTreeSingleIndexParams (15)));
  impl_->index->buildIndex ();
  impl_->poly = detail::toVtkPolyData (mesh);
  impl_->locator = vtkSmartPointer<vtkStaticCellLocator>::New ();
  impl_->locator->SetDataSet (impl_->poly);
  impl_->locator->BuildLocator ();
}

PointToSurfaceDistance::~PointToSurfaceDistance () { delete impl_; }

Eigen::VectorXd
PointToSurfaceDistance::distances (const PointMatrix &points, const Eigen::VectorXd *upper_bounds) const
{
  Eigen::VectorXd d (points.rows ());
  const Eigen::Index n = points.rows ();
#pragma omp parallel
  {
    auto cell = vtkSmartPointer<vtkGenericCell>::New ();
    std::vector<std::vector<int>> found (1);
    std::vector<std::vector<float>> fd (1);
    flann::SearchParams params (flann::FLANN_CHECKS_UNLIMITED, 0.0f, false);
#pragma omp for schedule(dynamic, 1024)
    for (Eigen::Index i = 0; i < n; ++i)
    {
      if (upper_bounds)
      {
        // With a bound D (the distance to a point of this surface), the closest point lies on a triangle whose
        // centroid is within D + reach: those triangles are few, and exact point-to-triangle tests finish the job.
        // Measured: the 10⁶ × 10⁶ comparison went from 21 s to 15 s against VTK's static cell locator (GetCell-bound).
        const double bound = (*upper_bounds)[i] * (1 + 1e-6) + 1e-6;
        float qp[3] = {points (i, 0), points (i, 1), points (i, 2)};
        flann::Matrix<float> q (qp, 1, 3);
        const float r = float (bound + impl_->reach);
        impl_->index->radiusSearch (q, found, fd, r * r, params);
        const Eigen::Vector3d p = points.row (i).transpose ().cast<double> ();
        double best = std::numeric_limits<double>::max ();
        for (int t : found[0])
        {
          const auto &tri = impl_->tris[t];
          best = std::min (best, pointTriangleDistance (p, impl_->v[tri[0]], impl_->v[tri[1]], impl_->v[tri[2]]));
        }
        if (best <= bound)
        {
          d[i] = best;
          continue;
        }
      }
      double x[3] = {points (i, 0), points (i, 1), points (i, 2)}, closest[3], d2 = 0;
      vtkIdType cell_id;
      int sub_id;
      impl_->locator->FindClosestPoint (x, closest, cell, cell_id, sub_id, d2);
      d[i] = std::sqrt (d2);
    }
  }
  return d;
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
  m.aad = 0.5 * (p2g_s.mean () + g2p_s.mean ());
  return m;
}

SurfaceDistanceReport
compareSurfaces (const pcl::PolygonMesh &pred, const pcl::PolygonMesh &gt, const SurfaceDistanceOptions &o)
{
  checkTriangleMesh (pred);
  checkTriangleMesh (gt);
  if (o.samples < 10 || !(o.keep_fraction > 0 && o.keep_fraction <= 1) || o.repeats < 1)
    throw std::invalid_argument ("distance options: samples >= 10, keep fraction in (0, 1], repeats >= 1");
  const PointMatrix a = sampleSurface (pred, o.samples, o.seed), b = sampleSurface (gt, o.samples, o.seed + 1);
  SurfaceDistanceReport r;
  std::vector<int> ia_nn, ib_nn;
  const Eigen::VectorXd d_ab = nearestDistances (a, b, &ia_nn), d_ba = nearestDistances (b, a, &ib_nn);
  // The nearest sample lies on the other surface, so its distance bounds the exact point-to-surface distance.
  const PointToSurfaceDistance to_gt (gt), to_pred (pred);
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
                 &SurfaceDistanceMetrics::accuracy, &SurfaceDistanceMetrics::completeness})
    stat (f, r.mean.*f, r.stddev.*f);

  const auto v = vertices (pred);
  PointMatrix pv (v.size (), 3);
  for (std::size_t i = 0; i < v.size (); ++i)
    pv.row (i) << v[i].x, v[i].y, v[i].z;
  r.pred_vertex_distance = to_gt.distances (pv);
  return r;
}
void
writeMeshWithScalars (const std::string &path, const pcl::PolygonMesh &mesh, const Eigen::VectorXd &values,
                      const std::string &name)
{
  if (std::size_t (values.size ()) != vertices (mesh).size ())
    throw std::runtime_error (path + ": one value per vertex needed");
  auto poly = detail::toVtkPolyData (mesh);
  auto arr = vtkSmartPointer<vtkDoubleArray>::New ();
  arr->SetName (name.c_str ());
  for (Eigen::Index i = 0; i < values.size (); ++i)
    arr->InsertNextValue (values[i]);
  poly->GetPointData ()->SetScalars (arr);
  const std::string tmp = path + ".partial.vtp";
  auto w = vtkSmartPointer<vtkXMLPolyDataWriter>::New ();
  w->SetFileName (tmp.c_str ());
  w->SetInputData (poly);
  if (w->Write () != 1 || std::rename (tmp.c_str (), path.c_str ()) != 0)
  {
    std::remove (tmp.c_str ());
    throw std::runtime_error (path + ": cannot write");
  }
}
} // namespace pcl_neural_sdf
