#include <pcl_neural_sdf/evaluation/mesh_topology.h>

#include "mesh/union_find.h"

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
using detail::UnionFind;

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

namespace
{
/** Vertices whose faces form more than one fan (faces joined through shared edges). */
std::size_t
nonManifoldVertices (const std::vector<std::array<std::uint32_t, 3>> &tris, std::size_t n)
{
  std::size_t count = 0;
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
      ++count;
  }
  return count;
}

/** A triangle's area, and its signed volume against the origin (the divergence theorem), added to the sums. */
void
addAreaAndVolume (const pcl::PointCloud<pcl::PointXYZ> &cloud, const std::array<std::uint32_t, 3> &f, double &area,
                  double &volume)
{
  const Eigen::Vector3d a = cloud[f[0]].getVector3fMap ().cast<double> ();
  const Eigen::Vector3d b = cloud[f[1]].getVector3fMap ().cast<double> ();
  const Eigen::Vector3d c = cloud[f[2]].getVector3fMap ().cast<double> ();
  area += 0.5 * (b - a).cross (c - a).norm ();
  volume += a.dot (b.cross (c)) / 6.0;
}

} // namespace

MeshTopology
computeMeshTopology (const pcl::PolygonMesh &input, double weld_tolerance)
{
  MeshTopology t;
  const TriangleMesh mesh =
      weldMesh (TriangleMesh::fromPolygonMesh (input, true), weld_tolerance, &t.welded_vertices, &t.degenerate_faces);
  const pcl::PointCloud<pcl::PointXYZ> &cloud = mesh.vertices;
  const std::size_t n = cloud.size ();
  const std::vector<std::array<std::uint32_t, 3>> &tris = mesh.faces;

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

  const std::vector<long> comp = componentLabels (mesh, t.components);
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

  t.non_manifold_vertices = nonManifoldVertices (tris, n);
  for (const auto &f : tris)
    addAreaAndVolume (cloud, f, t.area, t.volume);
  t.watertight = t.faces > 0 && t.boundary_edges == 0 && t.non_manifold_edges == 0;
  return t;
}

} // namespace pcl_neural_sdf
