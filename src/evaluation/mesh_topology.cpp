#include <pcl_neural_sdf/evaluation/mesh_topology.h>

#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace pcl_neural_sdf
{
namespace
{
struct UnionFind
{
  std::vector<std::size_t> p;
  explicit UnionFind (std::size_t n) : p (n) { std::iota (p.begin (), p.end (), 0); }
  std::size_t find (std::size_t x)
  {
    while (p[x] != x)
      x = p[x] = p[p[x]];
    return x;
  }
  void unite (std::size_t a, std::size_t b) { p[find (a)] = find (b); }
};

/** Connected components through shared vertices: a label 0…count−1 per vertex used by a face (in vertex order),
  * −1 for unused vertices. */
std::vector<long>
labelComponents (const std::vector<pcl::Vertices> &polygons, std::size_t n, std::size_t &count)
{
  UnionFind uf (n);
  std::vector<char> used (n, 0);
  for (const auto &poly : polygons)
    for (std::size_t c = 0; c < poly.vertices.size (); ++c)
    {
      used[poly.vertices[c]] = 1;
      if (c > 0)
        uf.unite (poly.vertices[c - 1], poly.vertices[c]);
    }
  std::vector<long> label (n, -1);
  std::unordered_map<std::size_t, long> of_root;
  for (std::size_t i = 0; i < n; ++i)
    if (used[i])
      label[i] = of_root.emplace (uf.find (i), static_cast<long> (of_root.size ())).first->second;
  count = of_root.size ();
  return label;
}

std::uint64_t
edgeKey (std::uint32_t a, std::uint32_t b)
{
  return (std::uint64_t (std::min (a, b)) << 32) | std::max (a, b);
}
} // namespace

std::string
MeshTopology::summary () const
{
  std::ostringstream s;
  s << "V=" << vertices << " E=" << edges << " F=" << faces << " components=" << components
    << " chi=" << euler_characteristic << " genus=" << genus << " boundary_loops=" << boundary_loops
    << " non_manifold_edges=" << non_manifold_edges << " non_manifold_vertices=" << non_manifold_vertices
    << " watertight=" << (watertight ? "yes" : "no") << " oriented=" << (consistently_oriented ? "yes" : "no")
    << " area=" << area << " volume=" << volume;
  return s.str ();
}

pcl::PolygonMesh
weldMesh (const pcl::PolygonMesh &mesh, double weld_tolerance, std::size_t *merged, std::size_t *degenerate)
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2 (mesh.cloud, cloud);
  const std::size_t n = cloud.size ();
  for (const auto &p : cloud)
    if (!std::isfinite (p.x) || !std::isfinite (p.y) || !std::isfinite (p.z))
      throw std::invalid_argument ("mesh has a non-finite vertex");

  // Weld: vertices in the same cell of a grid of size tolerance (or at identical positions) merge.
  std::vector<std::uint32_t> remap (n);
  std::size_t n_merged = 0;
  {
    std::map<std::array<std::int64_t, 3>, std::uint32_t> seen;
    const double q = weld_tolerance > 0 ? 1.0 / weld_tolerance : 0.0;
    for (std::size_t i = 0; i < n; ++i)
    {
      std::array<std::int64_t, 3> key;
      if (q > 0)
        key = {std::llround (cloud[i].x * q), std::llround (cloud[i].y * q), std::llround (cloud[i].z * q)};
      else
      {
        // Exact positions: use the float bit patterns (+0 and −0 unified).
        auto bits = [] (float f) {
          if (f == 0.f)
            f = 0.f;
          std::int32_t b;
          std::memcpy (&b, &f, 4);
          return std::int64_t (b);
        };
        key = {bits (cloud[i].x), bits (cloud[i].y), bits (cloud[i].z)};
      }
      auto it = seen.emplace (key, static_cast<std::uint32_t> (i)).first;
      remap[i] = it->second;
      n_merged += (remap[i] != i);
    }
  }
  std::vector<std::array<std::uint32_t, 3>> tris;
  tris.reserve (mesh.polygons.size ());
  std::size_t n_degenerate = 0;
  for (const auto &poly : mesh.polygons)
  {
    if (poly.vertices.size () != 3)
      throw std::invalid_argument ("mesh has a face with " + std::to_string (poly.vertices.size ()) +
                                   " vertices; only triangles are supported");
    std::array<std::uint32_t, 3> f;
    for (int c = 0; c < 3; ++c)
    {
      if (poly.vertices[c] < 0 || static_cast<std::size_t> (poly.vertices[c]) >= n)
        throw std::invalid_argument ("mesh face references vertex " + std::to_string (poly.vertices[c]) +
                                     " of " + std::to_string (n));
      f[c] = remap[poly.vertices[c]];
    }
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2])
    {
      ++n_degenerate;
      continue;
    }
    tris.push_back (f);
  }
  // Compact: keep the vertices faces use, in their original order.
  std::vector<std::int64_t> new_index (n, -1);
  pcl::PointCloud<pcl::PointXYZ> out_cloud;
  for (const auto &f : tris)
    for (auto v : f)
      new_index[v] = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (new_index[i] == 0)
    {
      new_index[i] = static_cast<std::int64_t> (out_cloud.size ());
      out_cloud.push_back (cloud[i]);
    }
  pcl::PolygonMesh out;
  pcl::toPCLPointCloud2 (out_cloud, out.cloud);
  out.header = mesh.header;
  out.polygons.resize (tris.size ());
  for (std::size_t t = 0; t < tris.size (); ++t)
    out.polygons[t].vertices = {static_cast<pcl::index_t> (new_index[tris[t][0]]), static_cast<pcl::index_t> (new_index[tris[t][1]]),
                                static_cast<pcl::index_t> (new_index[tris[t][2]])};
  if (merged)
    *merged = n_merged;
  if (degenerate)
    *degenerate = n_degenerate;
  return out;
}

pcl::PolygonMesh
largestComponents (const pcl::PolygonMesh &input, std::size_t count, double weld_tolerance)
{
  const pcl::PolygonMesh mesh = weldMesh (input, weld_tolerance);
  std::size_t components = 0;
  const std::vector<long> label = labelComponents (mesh.polygons, mesh.cloud.width * mesh.cloud.height, components);
  std::vector<std::size_t> faces (components, 0);
  for (const auto &poly : mesh.polygons)
    ++faces[label[poly.vertices[0]]];
  std::vector<std::size_t> order (faces.size ());
  std::iota (order.begin (), order.end (), 0);
  std::stable_sort (order.begin (), order.end (), [&] (std::size_t a, std::size_t b) { return faces[a] > faces[b]; });
  std::vector<char> keep (faces.size (), 0);
  for (std::size_t i = 0; i < std::min (count, order.size ()); ++i)
    keep[order[i]] = 1;
  pcl::PolygonMesh out;
  out.header = mesh.header;
  out.cloud = mesh.cloud;
  for (std::size_t f = 0; f < mesh.polygons.size (); ++f)
    if (keep[label[mesh.polygons[f].vertices[0]]])
      out.polygons.push_back (mesh.polygons[f]);
  return weldMesh (out);  // drops the vertices of the other components
}

MeshTopology
computeMeshTopology (const pcl::PolygonMesh &input, double weld_tolerance)
{
  MeshTopology t;
  const pcl::PolygonMesh mesh = weldMesh (input, weld_tolerance, &t.welded_vertices, &t.degenerate_faces);
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2 (mesh.cloud, cloud);
  const std::size_t n = cloud.size ();
  std::vector<std::array<std::uint32_t, 3>> tris (mesh.polygons.size ());
  for (std::size_t i = 0; i < tris.size (); ++i)
    for (int c = 0; c < 3; ++c)
      tris[i][c] = static_cast<std::uint32_t> (mesh.polygons[i].vertices[c]);

  std::vector<char> used (n, 0);
  for (const auto &f : tris)
    for (auto v : f)
      used[v] = 1;
  for (std::size_t i = 0; i < n; ++i)
    t.vertices += used[i];
  t.faces = tris.size ();

  // Edges: use count and direction balance (+1 for a→b with a<b, −1 otherwise).
  struct EdgeInfo
  {
    int count = 0, balance = 0;
  };
  std::unordered_map<std::uint64_t, EdgeInfo> edges;
  edges.reserve (tris.size () * 2);
  for (const auto &f : tris)
    for (int c = 0; c < 3; ++c)
    {
      const std::uint32_t a = f[c], b = f[(c + 1) % 3];
      auto &e = edges[edgeKey (a, b)];
      ++e.count;
      e.balance += (a < b) ? 1 : -1;
    }
  t.edges = edges.size ();
  t.consistently_oriented = true;
  UnionFind boundary_uf (n);
  std::vector<char> on_boundary (n, 0);
  for (const auto &kv : edges)
  {
    const auto a = static_cast<std::uint32_t> (kv.first >> 32), b = static_cast<std::uint32_t> (kv.first & 0xffffffffu);
    if (kv.second.count == 1)
    {
      ++t.boundary_edges;
      boundary_uf.unite (a, b);
      on_boundary[a] = on_boundary[b] = 1;
    }
    else if (kv.second.count > 2)
    {
      ++t.non_manifold_edges;
      t.consistently_oriented = false;
    }
    else if (kv.second.balance != 0)
      t.consistently_oriented = false;
  }

  const std::vector<long> comp = labelComponents (mesh.polygons, n, t.components);
  std::vector<long> cv (t.components, 0), ce (t.components, 0), cf (t.components, 0), cb (t.components, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (used[i])
      ++cv[comp[i]];
  for (const auto &f : tris)
    ++cf[comp[f[0]]];
  for (const auto &kv : edges)
    ++ce[comp[kv.first >> 32]];
  std::unordered_map<std::size_t, std::size_t> loop_roots;
  for (std::size_t i = 0; i < n; ++i)
    if (on_boundary[i] && loop_roots.emplace (boundary_uf.find (i), i).second)
      ++cb[comp[i]];
  t.boundary_loops = loop_roots.size ();

  t.component_genus.resize (t.components);
  t.component_faces.resize (t.components);
  for (std::size_t c = 0; c < t.components; ++c)
  {
    const long chi = cv[c] - ce[c] + cf[c];
    t.euler_characteristic += chi;
    t.component_genus[c] = (2 - chi - cb[c]) / 2;
    t.component_faces[c] = static_cast<std::size_t> (cf[c]);
    t.genus += t.component_genus[c];
  }

  // Non-manifold vertices: the faces around a vertex form more than one fan (joined through shared edges).
  {
    std::vector<std::vector<std::uint32_t>> vf (n);
    for (std::uint32_t fi = 0; fi < tris.size (); ++fi)
      for (auto v : tris[fi])
        vf[v].push_back (fi);
    for (std::size_t v = 0; v < n; ++v)
    {
      const auto &fs = vf[v];
      if (fs.size () < 2)
        continue;
      // Each incident face contributes the two other vertices; faces sharing one are in the same fan.
      UnionFind fan (fs.size ());
      std::unordered_map<std::uint32_t, std::size_t> first_face_of;
      for (std::size_t a = 0; a < fs.size (); ++a)
        for (auto w : tris[fs[a]])
        {
          if (w == v)
            continue;
          auto it = first_face_of.emplace (w, a);
          if (!it.second)
            fan.unite (a, it.first->second);
        }
      std::size_t roots = 0;
      for (std::size_t a = 0; a < fs.size (); ++a)
        roots += (fan.find (a) == a);
      if (roots > 1)
        ++t.non_manifold_vertices;
    }
  }

  for (const auto &f : tris)
  {
    const Eigen::Vector3d a = cloud[f[0]].getVector3fMap ().cast<double> ();
    const Eigen::Vector3d b = cloud[f[1]].getVector3fMap ().cast<double> ();
    const Eigen::Vector3d c = cloud[f[2]].getVector3fMap ().cast<double> ();
    t.area += 0.5 * (b - a).cross (c - a).norm ();
    t.volume += a.dot (b.cross (c)) / 6.0;
  }
  t.watertight = t.faces > 0 && t.boundary_edges == 0 && t.non_manifold_edges == 0;
  return t;
}

} // namespace pcl_neural_sdf
