#include <pcl_neural_sdf/meshing/mesh_projection.h>
#include <pcl_neural_sdf/mesh/triangle_mesh.h>

#include <pcl/kdtree/kdtree_flann.h>

#include <Eigen/Dense>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pcl_neural_sdf
{
namespace
{
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/** A point near a vertex in the vertex's frame: squared tangential distance, tangent coordinates, height. */
struct Local
{
  double rho2, a, b, h;
};

struct HeightFit
{
  bool ok = false;
  double height = 0;    ///< the fitted surface's height at the vertex (its constant term)
  double variance = 0;  ///< of `height`, per unit noise variance
  double residual = 0;  ///< weighted RMS residual of the fit
};

/** Weighted least-squares quadratic height h(a, b) over the points with ρ ≤ r and |h| ≤ slab (`near` ordered by
  * localPoints: those within r come first, and r is one of its radii),
  * Gaussian weights exp(−2ρ²/r²). Not ok with fewer than `min_count` points, or where their weighted centroid lies
  * more than 0.35 r off the vertex: the vertex is at the data's edge and the fit would extrapolate. */
HeightFit
fitHeights (const std::vector<Local> &near, double r, double slab, int min_count)
{
  // The normal equations of a quadratic in (a, b) are moments of the monomials a^p b^q, p + q <= 4: 15 of them with
  // the weights (A), 15 with their squares (B, for the variance), 6 of the heights — cheaper than outer products.
  HeightFit f;
  double m[15] = {}, m2[15] = {}, mh[6] = {};
  double hh = 0;
  int count = 0;
  const double r2 = r * r, inv_r = 1.0 / r;
  for (const Local &p : near)
  {
    if (p.rho2 > r2)
      break;  // `near` runs shell by shell: the rest lie beyond r
    if (std::abs (p.h) > slab)
      continue;
    const double a = p.a * inv_r, b = p.b * inv_r, w = std::exp (-2.0 * p.rho2 / r2), ww = w * w;
    const double a2 = a * a, ab = a * b, b2 = b * b;
    // degree 0, 1, 2, 3, 4 monomials, in the order momentIndex () gives them
    const double mono[15] = {1, a, b, a2, ab, b2, a2 * a, a2 * b, a * b2, b2 * b, a2 * a2, a2 * ab, a2 * b2, ab * b2, b2 * b2};
    for (int k = 0; k < 15; ++k)
    {
      m[k] += w * mono[k];
      m2[k] += ww * mono[k];
    }
    const double wh = w * p.h;
    for (int k = 0; k < 6; ++k)
      mh[k] += wh * mono[k];
    hh += wh * p.h;
    ++count;
  }
  // the centroid's offset, as a fraction of r: m[1], m[2] are Σ w a, Σ w b in units of r
  if (count < min_count || std::hypot (m[1], m[2]) > 0.35 * m[0])
    return f;
  // (p, q) exponents of the basis 1, a, b, a², ab, b², and the moment index of a^p b^q
  static const int ep[6] = {0, 1, 0, 2, 1, 0}, eq[6] = {0, 0, 1, 0, 1, 2};
  auto momentIndex = [] (int p, int q) {
    const int d = p + q;  // monomials of degree d start at d (d + 1) / 2 and run from a^d down to b^d
    return d * (d + 1) / 2 + q;
  };
  Matrix6d A, B;
  Vector6d rhs;
  for (int i = 0; i < 6; ++i)
  {
    rhs[i] = mh[i];
    for (int j = 0; j < 6; ++j)
    {
      const int k = momentIndex (ep[i] + ep[j], eq[i] + eq[j]);
      A (i, j) = m[k];
      B (i, j) = m2[k];
    }
  }
  const Eigen::LDLT<Matrix6d> ldlt (A);
  if (ldlt.info () != Eigen::Success)
    return f;
  const Vector6d c = ldlt.solve (rhs);
  const Vector6d e0 = ldlt.solve (Vector6d::Unit (0));
  // Σ w (h − φ·c)² = Σ w h² − c·rhs at the least-squares solution.
  const double rss = std::max (0.0, hh - c.dot (rhs));
  f.height = c[0];
  f.variance = e0.dot (B * e0);
  f.residual = std::sqrt (rss / m[0]);
  f.ok = std::isfinite (f.height) && std::isfinite (f.variance) && f.variance >= 0;
  return f;
}

/** Area-weighted vertex normals (unit; zero where no face has area). */
std::vector<Eigen::Vector3d>
vertexNormals (const TriangleMesh &m)
{
  std::vector<Eigen::Vector3d> n (m.vertices.size (), Eigen::Vector3d::Zero ());
  for (const auto &f : m.faces)
  {
    const Eigen::Vector3d a = m.vertex (f[0]), b = m.vertex (f[1]), c = m.vertex (f[2]);
    const Eigen::Vector3d fn = (b - a).cross (c - a);
    for (int k = 0; k < 3; ++k)
      n[f[k]] += fn;
  }
  for (auto &v : n)
    if (v.norm () > 0)
      v.normalize ();
  return n;
}

/** The points near one vertex (`near`), and the buffers that find them, reused from vertex to vertex. */
struct Neighbourhood
{
  std::vector<Local> near, unordered;
  std::vector<int> shell;
  std::vector<std::size_t> counts;
  pcl::Indices idx;
  std::vector<float> d2;
};

/** The points within radii.back () of `p` in the frame (n, t1, t2) centred at p, into nb.near ordered by the
  * smallest radius whose disc holds them (a counting sort: fitHeights stops at the first point beyond its radius). */
void
localPoints (const pcl::KdTreeFLANN<pcl::PointXYZ> &tree, const pcl::PointCloud<pcl::PointXYZ> &cloud,
             const pcl::PointXYZ &p, const Eigen::Vector3d &n, const std::vector<double> &radii, Neighbourhood &nb)
{
  std::vector<Local> &scratch = nb.unordered, &out = nb.near;
  std::vector<int> &shell = nb.shell;
  std::vector<std::size_t> &counts = nb.counts;
  scratch.clear ();
  shell.clear ();
  tree.radiusSearch (p, radii.back (), nb.idx, nb.d2);
  const Eigen::Vector3d o = p.getVector3fMap ().cast<double> ();
  const Eigen::Vector3d t1 = n.unitOrthogonal (), t2 = n.cross (t1);
  counts.assign (radii.size () + 1, 0);
  for (const auto i : nb.idx)
  {
    const Eigen::Vector3d q = cloud[i].getVector3fMap ().cast<double> () - o;
    const double a = q.dot (t1), b = q.dot (t2), rho2 = a * a + b * b;
    int j = 0;
    while (j < int (radii.size ()) && rho2 > radii[std::size_t (j)] * radii[std::size_t (j)])
      ++j;
    scratch.push_back ({rho2, a, b, q.dot (n)});
    shell.push_back (j);
    ++counts[std::size_t (j) + 1];
  }
  for (std::size_t j = 1; j < counts.size (); ++j)
    counts[j] += counts[j - 1];
  out.resize (scratch.size ());
  for (std::size_t k = 0; k < scratch.size (); ++k)
    out[counts[std::size_t (shell[k])]++] = scratch[k];
}
} // namespace

void
MeshProjectionOptions::validate () const
{
  auto require = [] (bool ok, const char *what) {
    if (!ok)
      throw std::invalid_argument (std::string ("mesh projection: ") + what);
  };
  require (confidence > 0 && confidence <= 100, "confidence must be in (0, 100]");
  require (min_radius > 0 && min_radius <= max_radius && max_radius <= 1e3,
           "radii must satisfy 0 < min_radius <= max_radius <= 1000 point spacings");
  require (radius_step > 1 && radius_step <= 10, "radius_step must be in (1, 10]");
  require (min_neighbours >= 6 && min_neighbours <= 100000, "min_neighbours must be in [6, 100000]");
  require (threads >= 0, "threads must be >= 0");
}

MeshProjectionReport
projectMeshOntoPoints (pcl::PolygonMesh &mesh, const PointMatrix &points, const MeshProjectionOptions &o)
{
  o.validate ();
  if (points.rows () < 2)
    throw std::invalid_argument ("mesh projection needs at least 2 points");
  if (!points.allFinite ())
    throw std::invalid_argument ("mesh projection: the points include NaN or infinite coordinates");
  TriangleMesh m = TriangleMesh::fromPolygonMesh (mesh, true);
  MeshProjectionReport rep;
  if (m.faces.empty ())
    return rep;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  cloud->resize (std::size_t (points.rows ()));
  for (Eigen::Index i = 0; i < points.rows (); ++i)
    (*cloud)[std::size_t (i)].getVector3fMap () = points.row (i).transpose ();
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setSortedResults (false);  // localPoints orders them by the tangential distance itself
  tree.setInputCloud (cloud);
  const int threads = o.threads > 0 ? o.threads : omp_get_num_procs ();

  // The spacing: mean nearest-neighbour distance over (at most) 2^16 evenly strided points.
  {
    const std::size_t stride = std::max<std::size_t> (1, cloud->size () >> 16);
    double sum = 0;
    std::size_t count = 0;
    pcl::Indices idx (2);
    std::vector<float> d2 (2);
    for (std::size_t i = 0; i < cloud->size (); i += stride, ++count)
      if (tree.nearestKSearch ((*cloud)[i], 2, idx, d2) == 2)
        sum += std::sqrt (double (d2[1]));
    rep.spacing = sum / double (count);
  }
  if (!(rep.spacing > 0))
    throw std::invalid_argument ("mesh projection: the points all coincide");
  for (double f = o.min_radius; f <= o.max_radius * (1 + 1e-9); f *= o.radius_step)
    rep.radii.push_back (f * rep.spacing);
  rep.radius_counts.assign (rep.radii.size (), 0);
  const std::vector<Eigen::Vector3d> normals = vertexNormals (m);
  const std::size_t nv = m.vertices.size ();

  // The noise: the median residual of fits on the second neighbourhood at (at most) 4000 strided vertices; at least
  // a hundredth of the spacing, so that noise-free points (residual ~0 on flat faces) still compare estimates.
  {
    const double r = rep.radii[std::min<std::size_t> (1, rep.radii.size () - 1)];
    const std::size_t stride = std::max<std::size_t> (1, nv / 4000);
    const std::vector<double> radius (1, r);
    std::vector<double> residuals;
    Neighbourhood nb;
    for (std::size_t v = 0; v < nv; v += stride)
    {
      if (normals[v].squaredNorm () == 0)
        continue;
      localPoints (tree, *cloud, m.vertices[v], normals[v], radius, nb);
      const HeightFit f = fitHeights (nb.near, r, r, o.min_neighbours);
      if (f.ok)
        residuals.push_back (f.residual);
    }
    double median = 0;
    if (!residuals.empty ())
    {
      std::nth_element (residuals.begin (), residuals.begin () + residuals.size () / 2, residuals.end ());
      median = residuals[residuals.size () / 2];
    }
    rep.noise = std::max (median, 0.01 * rep.spacing);
  }
  // Wide enough for the noise, narrow enough to leave out a thin wall's other side.
  rep.slab = std::max (4 * rep.noise, 3 * rep.spacing);

  std::vector<Eigen::Vector3f> moved (nv);
  std::vector<int> chosen (nv, -1);
#pragma omp parallel num_threads(threads)
  {
    Neighbourhood nb;
#pragma omp for schedule(dynamic, 256)
    for (std::int64_t vi = 0; vi < std::int64_t (nv); ++vi)
    {
      const std::size_t v = std::size_t (vi);
      moved[v] = m.vertices[v].getVector3fMap ();
      if (normals[v].squaredNorm () == 0)
        continue;
      localPoints (tree, *cloud, m.vertices[v], normals[v], rep.radii, nb);
      double lo = -HUGE_VAL, hi = HUGE_VAL, height = 0;
      int got = -1;
      for (std::size_t j = 0; j < rep.radii.size (); ++j)
      {
        const HeightFit f = fitHeights (nb.near, rep.radii[j], rep.slab, o.min_neighbours);
        if (!f.ok)
        {
          if (got < 0)
            continue;  // too few points yet: a larger neighbourhood may have enough
          break;
        }
        const double half = o.confidence * rep.noise * std::sqrt (f.variance);
        if (got >= 0 && (f.height - half > hi || f.height + half < lo))
          break;  // inconsistent with a smaller neighbourhood: the larger one sees other geometry
        lo = std::max (lo, f.height - half);
        hi = std::min (hi, f.height + half);
        height = f.height;
        got = int (j);
      }
      if (got < 0 || std::abs (height) > 0.5 * rep.slab)
        continue;
      chosen[v] = got;
      moved[v] = (m.vertex (v) + height * normals[v]).cast<float> ();
    }
  }
  double sum = 0;
  for (std::size_t v = 0; v < nv; ++v)
  {
    if (chosen[v] < 0)
    {
      ++rep.vertices_kept;
      continue;
    }
    const double d = (moved[v] - m.vertices[v].getVector3fMap ()).norm ();
    sum += d;
    rep.max_move = std::max (rep.max_move, d);
    ++rep.vertices_moved;
    ++rep.radius_counts[std::size_t (chosen[v])];
    m.vertices[v].getVector3fMap () = moved[v];
  }
  rep.mean_move = rep.vertices_moved ? sum / double (rep.vertices_moved) : 0;
  mesh = m.toPolygonMesh (mesh.header);
  return rep;
}
} // namespace pcl_neural_sdf
