#include <pcl_neural_sdf/simulation/phantom.h>
#include <pcl_neural_sdf/meshing/sdf_mesher.h>
#include <pcl_neural_sdf/mesh/triangle_mesh.h>
#include <pcl_neural_sdf/mesh/winding_number.h>

#include "io/poly_data_file.h"
#include "mesh/distance_transform.h"
#include "mesh/union_find.h"

#include <vtkCleanPolyData.h>
#include <vtkCellArray.h>
#include <vtkGenericCell.h>
#include <vtkStaticCellLocator.h>
#include <vtkPolyData.h>
#include <vtkPolyDataAlgorithm.h>
#include <vtkSmartPointer.h>
#include <vtkTriangleFilter.h>

#include <pcl/conversions.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <array>
#include <tuple>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <unordered_map>
#include <unordered_set>
#include <cmath>
#include <fstream>
#include <functional>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
using V = Eigen::Vector3d;

double
smoothUnion (double a, double b, double k)
{
  const double h = std::clamp (0.5 + 0.5 * (b - a) / k, 0.0, 1.0);
  return b + (a - b) * h - k * h * (1.0 - h);
}

double
roundedBox (const V &p, const V &half, double round)
{
  const V q = p.cwiseAbs () - half + V::Constant (round);
  return q.cwiseMax (0.0).norm () + std::min (q.maxCoeff (), 0.0) - round;
}

double
capsule (const V &p, const V &a, const V &b, double r)
{
  const V pa = p - a, ba = b - a;
  const double h = std::clamp (pa.dot (ba) / ba.squaredNorm (), 0.0, 1.0);
  return (pa - ba * h).norm () - r;
}

/** Torus around `axis` (0 = x, 2 = z) through the origin. */
double
torus (const V &p, double R, double r, int axis)
{
  const double b = std::hypot (p[(axis + 1) % 3], p[(axis + 2) % 3]);
  return std::hypot (b - R, p[axis]) - r;
}

/** A 2D shape of signed distance `d2` extruded to |h| ≤ `half`: exact where d2 is. */
double
extrude (double d2, double h, double half)
{
  const double wx = d2, wy = std::fabs (h) - half;
  return std::min (std::max (wx, wy), 0.0) + std::hypot (std::max (wx, 0.0), std::max (wy, 0.0));
}

/** A capped cylinder along x. */
double
cylinderX (const V &p, double radius, double half_length)
{
  return extrude (std::hypot (p.y (), p.z ()) - radius, p.x (), half_length);
}

/** A triangle's 2D signed distance (exact; Quilez's formulation), negative inside. */
double
triangle2d (const Eigen::Vector2d &p, const Eigen::Vector2d &a, const Eigen::Vector2d &b, const Eigen::Vector2d &c)
{
  const Eigen::Vector2d e[3] = {b - a, c - b, a - c}, v[3] = {p - a, p - b, p - c};
  const double s = e[0].x () * e[2].y () - e[0].y () * e[2].x () > 0 ? 1.0 : -1.0;
  double d2 = std::numeric_limits<double>::infinity (), side = std::numeric_limits<double>::infinity ();
  for (int k = 0; k < 3; ++k)
  {
    const Eigen::Vector2d q = v[k] - e[k] * std::clamp (v[k].dot (e[k]) / e[k].squaredNorm (), 0.0, 1.0);
    d2 = std::min (d2, q.squaredNorm ());
    side = std::min (side, s * (v[k].x () * e[k].y () - v[k].y () * e[k].x ()));
  }
  return side < 0 ? std::sqrt (d2) : -std::sqrt (d2);
}

/** A ring around the x axis through `centre`: radius R to the middle of its wall, a rectangular wall of radial half
  * thickness `half_wall` and axial half length `half_x`, edges rounded by `round`. Exact. */
double
ringX (const V &p, const V &centre, double R, double half_wall, double half_x, double round)
{
  const V q = p - centre;
  return extrude (std::fabs (std::hypot (q.y (), q.z ()) - R) - half_wall + round, q.x (), half_x - round) - round;
}

/** An atlas (C1), genus 3: a ring around the canal along x (radius 15 mm to the middle of its wall, radial half
  * thickness `ring_half`, 8 mm along the spine; the anterior arch deep, the posterior towards the probe), two lateral
  * masses, two transverse processes each a ring of radius `tr_radius` and radial half thickness `tr_half` around its
  * foramen at y = ±`tr_y`, and a posterior tubercle. */
double
atlas (const V &p, double ring_half, double round, double tr_y, double tr_radius, double tr_half)
{
  const double ring = ringX (p, V::Zero (), 15.0, ring_half, 4.0, round);
  const V m (p.x (), std::fabs (p.y ()), p.z ());
  const double mass = roundedBox (m - V (0, 16, 0), V (8, 5, 9), 2.0);
  const double transverse = ringX (m, V (0, tr_y, 2), tr_radius, tr_half, 3.0, round);
  const double tubercle = roundedBox (p - V (0, 0, 17), V (3, 3, 2), 1.0);
  return smoothUnion (smoothUnion (smoothUnion (ring, mass, 1.5), transverse, 1.5), tubercle, 1.0);
}

class AnalyticPhantom : public Phantom
{
public:
  AnalyticPhantom (std::string name, std::function<double (const V &)> f, V lo, V hi, int genus, bool lipschitz = true)
    : name_ (std::move (name)), f_ (std::move (f)), lo_ (lo), hi_ (hi), genus_ (genus), lipschitz_ (lipschitz)
  {
  }
  double sdf (const V &p) const override { return f_ (p); }
  double sdfTolerance () const override { return lipschitz_ ? 0.0 : std::numeric_limits<double>::infinity (); }
  V boxMin () const override { return lo_; }
  V boxMax () const override { return hi_; }
  std::string name () const override { return name_; }
  int expectedGenus () const override { return genus_; }

private:
  std::string name_;
  std::function<double (const V &)> f_;
  V lo_, hi_;
  int genus_;
  bool lipschitz_;
};

/** Where on a triangle the closest point to p lies: a vertex (0, 1, 2), an edge (3 + k: from vertex k to k + 1) or
  * the face (6). Decided by sign tests on the triangle's Voronoi regions (Ericson, Real-Time Collision Detection
  * 5.1.5), not by a tolerance on barycentric weights: a point far beyond a sharp tip or edge is classified by how
  * it lies, however the weights round. */
struct TrianglePoint
{
  V q;
  int feature = 6;
};

TrianglePoint
closestOnTriangle (const V &p, const V &a, const V &b, const V &c)
{
  const V ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot (ap), d2 = ac.dot (ap);
  if (d1 <= 0 && d2 <= 0)
    return {a, 0};
  const V bp = p - b;
  const double d3 = ab.dot (bp), d4 = ac.dot (bp);
  if (d3 >= 0 && d4 <= d3)
    return {b, 1};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0)
    return {a + ab * (d1 / (d1 - d3)), 3};
  const V cp = p - c;
  const double d5 = ab.dot (cp), d6 = ac.dot (cp);
  if (d6 >= 0 && d5 <= d6)
    return {c, 2};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0)
    return {a + ac * (d2 / (d2 - d6)), 5};
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return {b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))), 4};
  const double den = va + vb + vc;
  if (!(den > 0))  // zero area: its corners are marked singular, so the winding number signs what lands here
    return {a, 0};
  return {a + ab * (vb / den) + ac * (vc / den), 6};
}

/** A closed triangle mesh as a phantom, exactly: the distance is to the nearest triangle and the sign that of the
  * angle-weighted pseudo-normal of the nearest feature — face, edge or vertex — which is exact for a closed,
  * consistently oriented 2-manifold (Bærentzen & Aanæs 2005), thin plates and sharp edges included. VTK's static
  * cell locator finds the nearest triangle; which of its features holds the closest point is decided by exact
  * region tests; where the pseudo-normal is not defined (an edge of four triangles, two sheets touching at a vertex,
  * a zero-area triangle) or is perpendicular to p − q, the winding number signs the distance. A coarse grid of
  * the same exact values answers far from the surface, where its trilinear value (1-Lipschitz, off by at most a cell
  * diagonal) cannot have the wrong sign; nearer, every query is exact. The truth mesh is the input.
  * On construction the mesh is checked (closed and consistently oriented; turned outward if it was inside out) and
  * the signs against the generalised winding number near its sharpest features (selfTest). */
class MeshPhantom : public Phantom
{
public:
  MeshPhantom (const std::string &path, vtkSmartPointer<vtkPolyData> poly) : name_ (path)
  {
    double b[6];
    poly->GetBounds (b);
    lo_ = V (b[0], b[2], b[4]);
    hi_ = V (b[1], b[3], b[5]);
    for (vtkIdType i = 0; i < poly->GetNumberOfPoints (); ++i)
    {
      double x[3];
      poly->GetPoint (i, x);
      points_.emplace_back (x[0], x[1], x[2]);
      mesh_.vertices.push_back (pcl::PointXYZ (float (x[0]), float (x[1]), float (x[2])));
    }
    vtkIdType n = 0;
    const vtkIdType *ids = nullptr;
    auto polys = poly->GetPolys ();
    for (polys->InitTraversal (); polys->GetNextCell (n, ids);)
      if (n == 3)
        triangles_.push_back ({ids[0], ids[1], ids[2]});
    removeCancellingPairs ();
    checkClosedManifold ();
    orientOutward ();
    buildNormals ();
    auto cells = vtkSmartPointer<vtkCellArray>::New ();
    for (const auto &t : triangles_)
    {
      const vtkIdType tri[3] = {t[0], t[1], t[2]};
      cells->InsertNextCell (3, tri);
      mesh_.faces.push_back ({std::uint32_t (t[0]), std::uint32_t (t[1]), std::uint32_t (t[2])});
    }
    tris_ = vtkSmartPointer<vtkPolyData>::New ();
    tris_->SetPoints (poly->GetPoints ());
    tris_->SetPolys (cells);
    locator_ = vtkSmartPointer<vtkStaticCellLocator>::New ();
    locator_->SetDataSet (tris_);
    locator_->BuildLocator ();
    cell_ = vtkSmartPointer<vtkGenericCell>::New ();

    const double ext = (hi_ - lo_).maxCoeff ();
    h_ = ext / 96.0;
    origin_ = lo_ - V::Constant (3 * h_);
    for (int a = 0; a < 3; ++a)
      n_[a] = int (std::ceil ((hi_[a] - lo_[a]) / h_)) + 7;
    buildFarField ();
    selfTest ();
  }
  double sdf (const V &p) const override
  {
    double tolerance;
    return sdfWithTolerance (p, tolerance);
  }
  double sdfWithTolerance (const V &p, double &tolerance) const override
  {
    tolerance = 0;
    const V q = (p - origin_) / h_;
    const V c = q.cwiseMax (0.0).cwiseMin ((Eigen::Vector3i (n_[0], n_[1], n_[2]) - Eigen::Vector3i::Constant (2)).cast<double> ());
    const int i = int (c.x ()), j = int (c.y ()), k = int (c.z ());
    const double fx = c.x () - i, fy = c.y () - j, fz = c.z () - k;
    auto g = [&] (int a, int b, int d) { return double (grid_[idx (i + a, j + b, k + d)]); };
    const double v = (1 - fz) * ((1 - fy) * ((1 - fx) * g (0, 0, 0) + fx * g (1, 0, 0)) + fy * ((1 - fx) * g (0, 1, 0) + fx * g (1, 1, 0))) +
                     fz * ((1 - fy) * ((1 - fx) * g (0, 0, 1) + fx * g (1, 0, 1)) + fy * ((1 - fx) * g (0, 1, 1) + fx * g (1, 1, 1)));
    // Outside the sampled box: add the distance to it, so far points stay outside.
    if ((q - c).norm () > 0 || std::fabs (v) > 2 * h_)
    {
      tolerance = sdfTolerance ();
      return v + (q - c).norm () * h_;
    }
    return exactSdf (p);
  }
  V boxMin () const override { return lo_; }
  V boxMax () const override { return hi_; }
  std::string name () const override { return name_; }
  int expectedGenus () const override { return genus_; }
  /** Trilinear values of the distance are within √3 lattice steps of it (a corner is that far); with the far
    * field's upper bounds (buildFarField) their magnitude is at most 2·√3 steps above and √3 below it, so a block
    * whose centre's value exceeds its radius, the jitter and 3·√3 steps (twice this) has every pixel on that side;
    * the exact distance within 2 steps of the surface. */
  double sdfTolerance () const override { return 1.5 * std::sqrt (3.0) * h_; }
  /** The input mesh itself (triangles, welded as read; turned outward if it was inside out), not a re-meshing. */
  pcl::PolygonMesh groundTruthMesh (double) const override { return mesh_.toPolygonMesh (); }

  /** Distance to the nearest triangle, signed by the pseudo-normal of the nearest feature. */
  double exactSdf (const V &p) const
  {
    double x[3] = {p.x (), p.y (), p.z ()}, closest[3], d2 = 0;
    vtkIdType cell = -1;
    int sub = 0;
    locator_->FindClosestPoint (x, closest, cell_, cell, sub, d2);
    if (cell < 0)
      return std::numeric_limits<double>::infinity ();
    // The feature of the locator's triangle that holds the closest point, by exact region tests: where several
    // triangles share that point (an edge, a tip), each gives the same feature and so the same pseudo-normal.
    const std::size_t best_t = std::size_t (cell);
    const TrianglePoint best = closest3 (p, best_t);
    const double best_d2 = (p - best.q).squaredNorm ();
    const auto &t = triangles_[best_t];
    const double d = std::sqrt (best_d2);
    V normal = face_normal_[best_t];
    if (best.feature < 3)
    {
      const std::size_t v = std::size_t (t[best.feature]);
      if (singular_vertex_[v])
        return windingNumber (mesh_, p) > 0.5 ? -d : d;
      normal = vertex_normal_[v];
    }
    else if (best.feature < 6)
    {
      const int k = best.feature - 3;
      const std::uint64_t e = edgeKey (t[k], t[(k + 1) % 3]);
      if (singular_edge_.count (e))
        return windingNumber (mesh_, p) > 0.5 ? -d : d;
      normal = edge_normal_.at (e);
    }
    // Where the pseudo-normal is (nearly) perpendicular to p − q the sign is ill-conditioned (a knife edge whose
    // faces nearly cancel): the winding number decides.
    const double side = (p - best.q).dot (normal);
    if (std::fabs (side) <= 1e-3 * d * normal.norm ())
      return windingNumber (mesh_, p) > 0.5 ? -d : d;
    return side >= 0 ? d : -d;
  }

private:
  TrianglePoint closest3 (const V &p, std::size_t t) const
  {
    const auto &tri = triangles_[t];
    return closestOnTriangle (p, points_[std::size_t (tri[0])], points_[std::size_t (tri[1])], points_[std::size_t (tri[2])]);
  }

  /** Drops pairs of triangles on the same three vertices with opposite orientations (a fin folded flat by
    * decimation) and triangles with a repeated corner: they enclose nothing and leave the winding number as it is,
    * but a pair's edge normals cancel. */
  void removeCancellingPairs ()
  {
    std::unordered_map<std::string, std::vector<std::size_t>> by_corners[2];  // by orientation parity
    auto key = [] (std::array<vtkIdType, 3> t, int &parity) {
      parity = 0;
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2 - i; ++j)
          if (t[std::size_t (j)] > t[std::size_t (j + 1)])
          {
            std::swap (t[std::size_t (j)], t[std::size_t (j + 1)]);
            parity ^= 1;
          }
      return std::to_string (t[0]) + "," + std::to_string (t[1]) + "," + std::to_string (t[2]);
    };
    for (std::size_t i = 0; i < triangles_.size (); ++i)
    {
      int parity = 0;
      const std::string k = key (triangles_[i], parity);
      by_corners[parity][k].push_back (i);
    }
    std::vector<bool> drop (triangles_.size (), false);
    for (std::size_t i = 0; i < triangles_.size (); ++i)  // a repeated corner: no area, no solid angle
      drop[i] = triangles_[i][0] == triangles_[i][1] || triangles_[i][1] == triangles_[i][2] || triangles_[i][0] == triangles_[i][2];
    for (const auto &[k, even] : by_corners[0])
    {
      const auto odd = by_corners[1].find (k);
      if (odd == by_corners[1].end ())
        continue;
      for (std::size_t i = 0; i < std::min (even.size (), odd->second.size ()); ++i)
        drop[even[i]] = drop[odd->second[i]] = true;
    }
    std::vector<std::array<vtkIdType, 3>> kept;
    for (std::size_t i = 0; i < triangles_.size (); ++i)
      if (!drop[i])
        kept.push_back (triangles_[i]);
    triangles_.swap (kept);
  }

  /** Refuses what no sign can be given for: an open mesh, or neighbours that disagree on the orientation (an edge
    * used more often in one direction than in the other). Edges of more than two triangles, vertices where separate
    * sheets touch (a thin part decimated until two sides meet: the winding number is still 0 or 1 around them) and
    * the corners and edges of zero-area triangles are kept and marked: the pseudo-normal is not defined there, so
    * queries whose nearest point lies on them are signed by the winding number instead. */
  void checkClosedManifold ()
  {
    std::unordered_map<std::uint64_t, int> directed;  // (a → b) uses
    singular_vertex_.assign (points_.size (), false);
    for (const auto &t : triangles_)
    {
      const V nrm = (points_[std::size_t (t[1])] - points_[std::size_t (t[0])]).cross (points_[std::size_t (t[2])] - points_[std::size_t (t[0])]);
      if (!(nrm.norm () > 0))  // zero area: no normal of its own, so its corners and edges are signed by winding
        for (int k = 0; k < 3; ++k)
        {
          singular_vertex_[std::size_t (t[k])] = true;
          singular_edge_.insert (edgeKey (t[k], t[(k + 1) % 3]));
        }
      for (int k = 0; k < 3; ++k)
        ++directed[(std::uint64_t (t[k]) << 32) | std::uint64_t (t[(k + 1) % 3])];
    }
    std::size_t open = 0, flipped = 0;
    for (const auto &[key, uses] : directed)
    {
      const std::uint64_t a = key >> 32, b = key & 0xffffffffu;
      const auto back = directed.find ((b << 32) | a);
      const int reverse = back == directed.end () ? 0 : back->second;
      if (reverse == 0 && uses == 1)
        ++open;
      else if (uses != reverse)
        ++flipped;
      else if (uses > 1)
      {
        singular_edge_.insert (edgeKey (vtkIdType (a), vtkIdType (b)));
        singular_vertex_[a] = singular_vertex_[b] = true;
      }
    }
    if (flipped)
      throw std::runtime_error (name_ + ": not a phantom: the mesh is inconsistently oriented (" +
                                std::to_string (flipped) + " edges used more often in one direction than the other)");
    if (open)
      throw std::runtime_error (name_ + ": not a phantom: the mesh is open (" + std::to_string (open) +
                                " boundary edges); a phantom must be a closed surface");
    std::vector<std::vector<std::size_t>> around (points_.size ());
    for (std::size_t i = 0; i < triangles_.size (); ++i)
      for (int k = 0; k < 3; ++k)
        around[std::size_t (triangles_[i][k])].push_back (i);
    for (std::size_t v = 0; v < around.size (); ++v)
      if (!around[v].empty () && fanSize (vtkIdType (v), around[v]) != around[v].size ())
        singular_vertex_[v] = true;
  }

  /** The triangles reached from the first one around vertex v across shared edges. */
  std::size_t fanSize (vtkIdType v, const std::vector<std::size_t> &tris) const
  {
    std::vector<bool> seen (tris.size (), false);
    std::vector<std::size_t> stack{0};
    seen[0] = true;
    std::size_t count = 1;
    auto others = [&] (std::size_t t) {
      std::array<vtkIdType, 2> o{};
      int n = 0;
      for (int k = 0; k < 3; ++k)
        if (triangles_[t][k] != v)
          o[std::size_t (n++ & 1)] = triangles_[t][k];
      return o;
    };
    while (!stack.empty ())
    {
      const auto oa = others (tris[stack.back ()]);
      stack.pop_back ();
      for (std::size_t j = 0; j < tris.size (); ++j)
      {
        if (seen[j])
          continue;
        const auto ob = others (tris[j]);
        if (ob[0] == oa[0] || ob[0] == oa[1] || ob[1] == oa[0] || ob[1] == oa[1])
        {
          seen[j] = true;
          ++count;
          stack.push_back (j);
        }
      }
    }
    return count;
  }

  /** A consistently oriented closed mesh encloses a signed volume: negative means inside out, so every triangle is
    * flipped (the truth mesh too). */
  void orientOutward ()
  {
    double volume = 0;
    for (const auto &t : triangles_)
      volume += points_[std::size_t (t[0])].dot (points_[std::size_t (t[1])].cross (points_[std::size_t (t[2])])) / 6.0;
    if (volume < 0)
      for (auto &t : triangles_)
        std::swap (t[1], t[2]);
    if (volume == 0)
      throw std::runtime_error (name_ + ": not a phantom: the closed mesh encloses no volume");
  }

  void buildNormals ()
  {
    vertex_normal_.assign (points_.size (), V::Zero ());
    for (const auto &t : triangles_)
    {
      const V &p0 = points_[std::size_t (t[0])], &p1 = points_[std::size_t (t[1])], &p2 = points_[std::size_t (t[2])];
      const V unit = (p1 - p0).cross (p2 - p0).normalized ();
      face_normal_.push_back (unit);
      for (int k = 0; k < 3; ++k)
      {
        const V e1 = points_[std::size_t (t[(k + 1) % 3])] - points_[std::size_t (t[k])],
                e2 = points_[std::size_t (t[(k + 2) % 3])] - points_[std::size_t (t[k])];
        const double angle = std::atan2 (e1.cross (e2).norm (), e1.dot (e2));
        vertex_normal_[std::size_t (t[k])] += angle * unit;
        // emplace, not operator[]: an Eigen vector's default constructor leaves it uninitialised.
        edge_normal_.emplace (edgeKey (t[k], t[(k + 1) % 3]), V::Zero ()).first->second += unit;
      }
    }
    // Genus of the closed pieces by Euler's formula: Σ gᵢ = (2·pieces − (V − E + F)) / 2.
    detail::UnionFind pieces (points_.size ());
    for (const auto &t : triangles_)
    {
      pieces.unite (std::size_t (t[0]), std::size_t (t[1]));
      pieces.unite (std::size_t (t[0]), std::size_t (t[2]));
    }
    long count = 0;
    for (std::size_t v = 0; v < points_.size (); ++v)
      count += pieces.find (v) == v;
    const long chi = long (points_.size ()) - long (edge_normal_.size ()) + long (triangles_.size ());
    genus_ = int ((2 * count - chi) / 2);
  }

  /** The lattice of the trilinear far field. Exact distances only at the nodes within kBand steps of a triangle's
    * box (every node within kBand steps of the surface: O(surface) exact queries, not one per node of the box).
    * Every other node n gets ±(|n − b| + kBand·h), b the nearest exact node of its side with |distance| ≤ kBand·h,
    * the side that of the nearer such node: the nearest one lies on n's side (one across the
    * surface is at least 2·kBand·h − √3·h farther), and the value is an upper bound of |distance (n)|, at most √3·h
    * above it (the node nearest the point kBand·h out along n's closest direction). kBand = 3 keeps every corner of
    * a point within 1.2 steps of the surface exact, so the masks near it do not depend on the bound. */
  void buildFarField ()
  {
    constexpr int kBand = 3;
    const std::array<int, 3> dims{{n_[0], n_[1], n_[2]}};
    const std::size_t n = std::size_t (n_[0]) * n_[1] * n_[2];
    std::vector<unsigned char> exact (n, 0);
    for (const auto &t : triangles_)
    {
      V lo = points_[std::size_t (t[0])], hi = lo;
      for (int k = 1; k < 3; ++k)
      {
        lo = lo.cwiseMin (points_[std::size_t (t[k])]);
        hi = hi.cwiseMax (points_[std::size_t (t[k])]);
      }
      int from[3], to[3];
      for (int a = 0; a < 3; ++a)
      {
        from[a] = std::max (0, int (std::ceil ((lo[a] - origin_[a]) / h_ - kBand)));
        to[a] = std::min (n_[a] - 1, int (std::floor ((hi[a] - origin_[a]) / h_ + kBand)));
      }
      for (int k = from[2]; k <= to[2]; ++k)
        for (int j = from[1]; j <= to[1]; ++j)
          for (int i = from[0]; i <= to[0]; ++i)
            exact[idx (i, j, k)] = 1;
    }
    grid_.assign (n, 0.f);
    std::vector<unsigned char> band_out (n, 0), band_in (n, 0);
    const double band = kBand * h_;
    for (int k = 0; k < n_[2]; ++k)
      for (int j = 0; j < n_[1]; ++j)
        for (int i = 0; i < n_[0]; ++i)
        {
          const std::size_t node = idx (i, j, k);
          if (!exact[node])
            continue;
          const double d = exactSdf (origin_ + V (i, j, k) * h_);
          grid_[node] = float (d);
          if (std::fabs (d) <= band)
            (d < 0 ? band_in : band_out)[node] = 1;
        }
    const std::vector<float> to_out = detail::squaredDistanceTransform (band_out, dims),
                             to_in = detail::squaredDistanceTransform (band_in, dims);
    for (std::size_t node = 0; node < n; ++node)
      if (!exact[node])
        grid_[node] = to_out[node] <= to_in[node] ? float (std::sqrt (double (to_out[node])) * h_ + band)
                                                  : -float (std::sqrt (double (to_in[node])) * h_ + band);
  }

  /** The signs near the sharpest features (the points a wrong feature choice gets wrong) and a few grid cells
    * beyond them (what sdf() answers far away) against the generalised winding number: a disagreement is an error
    * naming the mesh, not a silently wrong sweep. Every feature of a mesh of a few thousand triangles; the sharpest
    * within ~5·10⁷ solid angles (about a second) of a large one. */
  void selfTest () const
  {
    // (sharpness, point, outward direction): 1 − cos of an edge's dihedral angle; for a vertex, 1 − |Σ αᵢnᵢ| / Σ αᵢ.
    std::vector<std::tuple<double, V, V>> features;
    std::vector<double> angle_sum (points_.size (), 0.0);
    for (const auto &t : triangles_)
      for (int k = 0; k < 3; ++k)
      {
        const V e1 = points_[std::size_t (t[(k + 1) % 3])] - points_[std::size_t (t[k])],
                e2 = points_[std::size_t (t[(k + 2) % 3])] - points_[std::size_t (t[k])];
        angle_sum[std::size_t (t[k])] += std::atan2 (e1.cross (e2).norm (), e1.dot (e2));
      }
    for (std::size_t v = 0; v < points_.size (); ++v)
      if (angle_sum[v] > 0)
        features.emplace_back (1.0 - vertex_normal_[v].norm () / angle_sum[v], points_[v], vertex_normal_[v]);
    for (const auto &t : triangles_)
      for (int k = 0; k < 3; ++k)
      {
        const auto a = t[k], b = t[(k + 1) % 3];
        if (a < b)
        {
          const V &n = edge_normal_.at (edgeKey (a, b));
          features.emplace_back (2.0 - 0.5 * n.squaredNorm (), 0.5 * (points_[std::size_t (a)] + points_[std::size_t (b)]), n);
        }
      }
    std::stable_sort (features.begin (), features.end (),
                      [] (const auto &x, const auto &y) { return std::get<0> (x) > std::get<0> (y); });
    const std::size_t budget = std::max<std::size_t> (400, std::size_t (5e7) / std::max<std::size_t> (1, triangles_.size ()));
    std::size_t wrong = 0, tested = 0;
    V first = V::Zero ();
    for (std::size_t f = 0; f < features.size () && tested < budget; ++f)
    {
      const V &q = std::get<1> (features[f]);
      const V u = std::get<2> (features[f]).normalized ();
      // Out along the feature's normal (near: exact; 1.5 and 4 cells: the coarse grid), and a little in.
      for (const double step : {0.15, 0.5, 1.5, 4.0, -0.15, -0.4})
      {
        const V p = q + step * h_ * u;
        const double d = sdf (p);
        if (std::fabs (d) < 0.1 * h_)
          continue;  // within a tenth of a cell (a few hundredths of a mm): a fold of a decimated mesh, not a tip
        ++tested;
        if ((windingNumber (mesh_, p) > 0.5) != (d < 0) && wrong++ == 0)
          first = p;
      }
    }
    if (wrong)
    {
      char buf[200];
      std::snprintf (buf, sizeof buf, "%zu of %zu points near its sharpest edges and tips (the first at %.4g, %.4g, %.4g)",
                     wrong, tested, first.x (), first.y (), first.z ());
      throw std::runtime_error (name_ + ": not a phantom: its signed distance disagrees with the winding number at " +
                                buf + "; is the mesh self-intersecting?");
    }
  }

  static std::uint64_t edgeKey (vtkIdType a, vtkIdType b)
  {
    return (std::uint64_t (std::min (a, b)) << 32) | std::uint64_t (std::max (a, b));
  }
  std::size_t idx (int i, int j, int k) const { return std::size_t (i) + std::size_t (n_[0]) * (j + std::size_t (n_[1]) * k); }
  std::string name_;
  V lo_, hi_, origin_;
  double h_ = 1;
  int n_[3];
  int genus_ = 0;
  std::vector<float> grid_;
  std::vector<V> points_;
  std::vector<std::array<vtkIdType, 3>> triangles_;
  TriangleMesh mesh_;  ///< the same triangles, outward, for the truth file and the winding number
  std::vector<V> face_normal_, vertex_normal_;
  std::unordered_map<std::uint64_t, V> edge_normal_;
  std::unordered_set<std::uint64_t> singular_edge_;  ///< edges of more than two triangles
  std::vector<bool> singular_vertex_;                ///< their ends, and vertices where separate sheets touch
  vtkSmartPointer<vtkPolyData> tris_;
  vtkSmartPointer<vtkStaticCellLocator> locator_;
  vtkSmartPointer<vtkGenericCell> cell_;  ///< the locator's scratch cell (the simulator queries from one thread)
};
} // namespace

pcl::PolygonMesh
Phantom::groundTruthMesh (double voxel) const
{
  const V pad = V::Constant (3 * voxel);
  const V lo = boxMin () - pad, hi = boxMax () + pad;
  SdfMesher mesher;
  mesher.setResolution (std::max (8, int (std::ceil ((hi - lo).maxCoeff () / voxel))));
  mesher.setDense (false);
  pcl::PolygonMesh mesh;
  mesher.extract (
      [this] (const float *x, std::size_t n, float *out) {
        for (std::size_t i = 0; i < n; ++i)
          out[i] = float (sdf (V (x[3 * i], x[3 * i + 1], x[3 * i + 2])));
      },
      lo, hi, mesh);
  return mesh;
}

namespace
{
// The built-in phantoms' signed distances, mm; x is the long axis (the sweep direction).
double
ellipsoidSdf (const V &p)
{
  const V r (20, 12, 9);
  const double k0 = p.cwiseQuotient (r).norm (), k1 = p.cwiseQuotient (r.cwiseProduct (r)).norm ();
  return k1 > 0 ? k0 * (k0 - 1.0) / k1 : -r.minCoeff ();
}

double
vertebraSdf (const V &p)
{
  // Body (a cylinder along the spine, deep), the neural arch (a ring around the canal: the foramen),
  // the spinous process (towards the probe) and two transverse processes.
  const double body = cylinderX (p - V (0, 0, -11), 12.0, 8.0);
  const double arch = std::max (torus (p - V (0, 0, 3), 9.0, 3.0, 0), std::fabs (p.x ()) - 6.0);
  const double spinous = roundedBox (p - V (0, 0, 16), V (3.5, 2.5, 5.0), 1.5);
  const double transverse = roundedBox (V (p.x (), std::fabs (p.y ()), p.z ()) - V (0, 14.5, 5), V (3.0, 6.0, 2.2), 1.5);
  double d = smoothUnion (body, arch, 2.0);
  d = smoothUnion (d, spinous, 2.0);
  return smoothUnion (d, transverse, 2.0);
}

double
carotidSdf (const V &p)
{
  // A Y: common carotid into internal and external branches (lumen filled, as a segmentation mask).
  const double cca = capsule (p, V (-26, 0, 0), V (0, 0, 0), 4.0);
  const double ica = capsule (p, V (0, 0, 0), V (26, 7, 1.5), 3.2);
  const double eca = capsule (p, V (0, 0, 0), V (26, -7, -1.5), 2.6);
  return smoothUnion (smoothUnion (cca, ica, 2.0), eca, 2.0);
}

double
hipSdf (const V &p)
{
  // A curved plate with a hole (the obturator foramen): genus 1.
  V q = p;
  q.z () -= 0.012 * (p.x () * p.x () + p.y () * p.y ());
  const double plate = roundedBox (q, V (22, 15, 3.0), 2.0);
  const double hole = std::hypot (p.x () - 5.0, p.y () / 0.8) - 6.0;
  return std::max (plate, -hole);
}

double
sacrumSdf (const V &p)
{
  // A large bone (127 mm): a tapered wedge (22 mm thick at the base, 8 at the tip), curved
  // along the spine, with four pairs of foramina through it (radius 5 down to 3.5 mm): genus 8. The bend and
  // the taper shear space by up to 0.48 near the box (largest stretch 1.27): divided by it, the distance
  // stays a conservative bound.
  const double bend = -0.003 * (p.x () - 5.0) * (p.x () - 5.0);
  const double half = 11.0 - 0.06 * (p.x () + 55.0);
  const double outline = triangle2d (p.head<2> (), {-55, -52}, {62, 0}, {-55, 52}) - 5.0;
  double d = extrude (outline, p.z () - bend, half) / 1.28;
  for (int k = 0; k < 4; ++k)
  {
    const double xc = -35.0 + 20.0 * k, yc = 20.0 - 0.12 * (xc + 35.0), r = 5.0 - 0.5 * k;
    d = std::max (d, r - std::hypot (p.x () - xc, std::fabs (p.y ()) - yc));
  }
  return d;
}

double
scapulaSdf (const V &p)
{
  // A large thin bone (133 mm): a triangular blade 2 mm thick, bent across (its edges 8 mm
  // below its middle), with a spine (a wall rising from the blade to 10 mm above it at the acromion) and a
  // glenoid (a 12 x 10 x 18 mm block at the lateral angle), both placed on the bent blade. The bend shears
  // space by up to 0.42 near the box (largest stretch 1.23, the spine's slope on top): divided by 1.25, the
  // distance stays a conservative bound.
  const V q (p.x (), p.y (), p.z () + 0.004 * p.y () * p.y ());
  const double outline = triangle2d (q.head<2> (), {-60, -35}, {65, -35}, {-50, 40}) - 4.0;
  const double blade = extrude (outline, q.z (), 1.0);
  // The spine: a 4 mm wall along a line across the blade, its top rising from 3 to 10 mm above the mid-surface.
  const Eigen::Vector2d a (-25, -33), ab = Eigen::Vector2d (-54, 40) - a;
  const double t = std::clamp ((q.head<2> () - a).dot (ab) / ab.squaredNorm (), 0.0, 1.0);
  const double half_height = 0.5 * (3.0 + 7.0 * t);
  const double spine = std::max ((q.head<2> () - a - t * ab).norm () - 2.0, std::fabs (q.z () - half_height) - half_height);
  const double glenoid = roundedBox (q - V (-52, 42, 0), V (6, 5, 9), 3.0);
  return smoothUnion (smoothUnion (blade, spine, 2.0), glenoid, 2.0) / 1.25;
}
double
bracketSdf (const V &p)
{
  // A machined L-bracket (a CAD part: flat faces, sharp edges, no rounding): a 40 x 24 x 5 mm base and a 5 mm upright
  // 21 mm high at one end, each with an 8 mm through-hole — genus 2. The boxes are exact; the union and the holes
  // keep the distance a conservative bound inside and exact outside.
  const double base = roundedBox (p, V (20, 12, 2.5), 0);
  const double upright = roundedBox (p - V (-17.5, 0, 12), V (2.5, 12, 10.5), 0);
  double d = std::min (base, upright);
  d = std::max (d, 4.0 - std::hypot (p.x () - 5.0, p.y ()));   // the base's hole, along z
  return std::max (d, 4.0 - std::hypot (p.y (), p.z () - 13.0));  // the upright's, along x
}
} // namespace

namespace
{
/** Phantom::scaled. Its truth is the inner phantom's triangles, scaled. */
class ScaledPhantom : public Phantom
{
public:
  ScaledPhantom (std::shared_ptr<const Phantom> inner, double factor) : inner_ (std::move (inner)), f_ (factor) {}
  double sdf (const V &p) const override { return f_ * inner_->sdf (p / f_); }
  double sdfTolerance () const override { return f_ * inner_->sdfTolerance (); }
  double sdfWithTolerance (const V &p, double &tolerance) const override
  {
    const double d = f_ * inner_->sdfWithTolerance (p / f_, tolerance);
    tolerance *= f_;
    return d;
  }
  V boxMin () const override { return f_ * inner_->boxMin (); }
  V boxMax () const override { return f_ * inner_->boxMax (); }
  std::string name () const override
  {
    char buf[32];
    std::snprintf (buf, sizeof buf, "_x%g", f_);
    return inner_->name () + buf;
  }
  int expectedGenus () const override { return inner_->expectedGenus (); }
  pcl::PolygonMesh groundTruthMesh (double voxel) const override
  {
    // The inner phantom's truth scaled: the same triangles at every scale (an analytic one's marching cubes at
    // factor·voxel: 0.75 mm at ×3, whose chords are within ~0.02 mm of a smooth surface), a mesh phantom's own.
    pcl::PolygonMesh mesh = inner_->groundTruthMesh (voxel);
    pcl::PointCloud<pcl::PointXYZ> cloud;
    pcl::fromPCLPointCloud2 (mesh.cloud, cloud);
    for (auto &q : cloud)
      q.getVector3fMap () *= float (f_);
    pcl::toPCLPointCloud2 (cloud, mesh.cloud);
    return mesh;
  }

private:
  std::shared_ptr<const Phantom> inner_;
  double f_;
};
} // namespace

std::shared_ptr<Phantom>
Phantom::scaled (std::shared_ptr<const Phantom> phantom, double factor)
{
  if (!(factor > 0) || !std::isfinite (factor))
    throw std::invalid_argument ("a phantom's scale must be a positive number, not " + std::to_string (factor));
  return std::make_shared<ScaledPhantom> (std::move (phantom), factor);
}

std::vector<std::string>
Phantom::builtInNames ()
{
  return {"sphere", "ellipsoid", "torus", "vertebra", "carotid", "hip", "atlas", "atlas_thin", "sacrum", "scapula", "bracket", "plate"};
}

std::shared_ptr<Phantom>
Phantom::builtIn (const std::string &name)
{
  // Sizes in mm, of the order of the paper's phantoms; x is the long axis (the sweep direction).
  if (name == "sphere")
    return std::make_shared<AnalyticPhantom> (
        name, [] (const V &p) { return p.norm () - 12.0; }, V::Constant (-12), V::Constant (12), 0);
  if (name == "ellipsoid")
    return std::make_shared<AnalyticPhantom> (name, ellipsoidSdf, V (-20, -12, -9), V (20, 12, 9), 0, false);
  if (name == "torus")
    return std::make_shared<AnalyticPhantom> (
        name, [] (const V &p) { return torus (p, 14.0, 5.0, 2); }, V (-19, -19, -5), V (19, 19, 5), 1);
  if (name == "vertebra")
    return std::make_shared<AnalyticPhantom> (name, vertebraSdf, V (-8, -21.5, -23), V (8, 21.5, 21), 1);
  if (name == "carotid")
    return std::make_shared<AnalyticPhantom> (name, carotidSdf, V (-30, -11, -6), V (29.2, 11, 6), 0);
  if (name == "hip")
    return std::make_shared<AnalyticPhantom> (name, hipSdf, V (-22, -15, -3), V (22, 15, 3 + 0.012 * (22 * 22 + 15 * 15)), 1);
  if (name == "atlas")
    // The first cervical vertebra, genus 3 with 3 mm arches: the ring around the canal 3 mm thick radially,
    // the transverse rings 4 mm thick around their 7 mm foramina.
    return std::make_shared<AnalyticPhantom> (
        name, [] (const V &p) { return atlas (p, 1.5, 0.5, 27.0, 5.5, 2.0); }, V (-8, -34.5, -16.5), V (8, 34.5, 19), 3);
  if (name == "atlas_thin")
    // The atlas with thin arches, as a real C1's are: the ring 1.6 mm thick radially, the transverse rings 2 mm
    // thick around the same 7 mm foramina — 3 to 4 voxels of a 0.5 mm grid, where a closing or a blur can cut them.
    return std::make_shared<AnalyticPhantom> (
        name, [] (const V &p) { return atlas (p, 0.8, 0.4, 26.0, 4.5, 1.0); }, V (-8, -31.5, -15.8), V (8, 31.5, 19), 3);
  if (name == "sacrum")
    return std::make_shared<AnalyticPhantom> (name, sacrumSdf, V (-60, -57, -24.5), V (67, 57, 8), 8);
  if (name == "scapula")
    return std::make_shared<AnalyticPhantom> (name, scapulaSdf, V (-64, -39, -17.5), V (69, 47, 7.5), 0);
  if (name == "bracket")
    return std::make_shared<AnalyticPhantom> (name, bracketSdf, V (-20, -12, -2.5), V (20, 12, 22.5), 2);
  if (name == "plate")
    // A thin flat plate with sharp edges, 50 x 35 x 1.5 mm: at 0.5 mm of noise its two faces' points overlap.
    return std::make_shared<AnalyticPhantom> (
        name, [] (const V &p) { return roundedBox (p, V (25, 17.5, 0.75), 0); }, V (-25, -17.5, -0.75), V (25, 17.5, 0.75), 0);
  throw std::invalid_argument ("unknown phantom '" + name +
                               "' (built-in: sphere, ellipsoid, torus, vertebra, carotid, hip, atlas, atlas_thin, sacrum, scapula, bracket, plate; or a mesh file)");
}

std::shared_ptr<Phantom>
Phantom::fromMeshFile (const std::string &path)
{
  const vtkSmartPointer<vtkPolyData> read = detail::readPolyDataFile (path);
  auto tri = vtkSmartPointer<vtkTriangleFilter>::New ();
  tri->SetInputData (read);
  auto clean = vtkSmartPointer<vtkCleanPolyData>::New ();
  clean->SetInputConnection (tri->GetOutputPort ());
  // Coincident points merged (an STL repeats them per triangle); the orientation is the file's, checked, not repaired.
  clean->PointMergingOn ();
  clean->SetTolerance (0.0);
  clean->ConvertLinesToPointsOff ();
  clean->ConvertPolysToLinesOff ();
  clean->ConvertStripsToPolysOff ();
  clean->Update ();
  vtkSmartPointer<vtkPolyData> poly = clean->GetOutput ();
  if (poly->GetNumberOfPolys () == 0)
    throw std::runtime_error (path + ": the mesh has no triangles (unreadable or empty)");
  return std::make_shared<MeshPhantom> (path, poly);
}

} // namespace pcl_neural_sdf
