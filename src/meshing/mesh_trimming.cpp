#include <pcl_neural_sdf/meshing/mesh_trimming.h>
#include <pcl_neural_sdf/mesh/triangle_mesh.h>

#include "mesh/union_find.h"

#include <pcl/kdtree/kdtree_flann.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

namespace pcl_neural_sdf
{
namespace
{
/** Keeps the faces `keep` says, and the vertices they use (renumbered). */
TriangleMesh
keptFaces (const TriangleMesh &in, const std::vector<char> &keep)
{
  TriangleMesh out;
  std::vector<std::uint32_t> renumber (in.vertices.size (), std::numeric_limits<std::uint32_t>::max ());
  for (std::size_t i = 0; i < in.faces.size (); ++i)
  {
    if (!keep[i])
      continue;
    std::array<std::uint32_t, 3> g;
    for (int k = 0; k < 3; ++k)
    {
      std::uint32_t &r = renumber[in.faces[i][k]];
      if (r == std::numeric_limits<std::uint32_t>::max ())
      {
        r = std::uint32_t (out.vertices.size ());
        out.vertices.push_back (in.vertices[in.faces[i][k]]);
      }
      g[k] = r;
    }
    out.faces.push_back (g);
  }
  return out;
}

/** Marks for removal, at every vertex where the cut left two or more fans of faces that share no edge around it (a
  * bowtie: non-manifold), every fan but the largest. Returns how many faces it marked. */
std::size_t
markSmallerFans (const TriangleMesh &m, std::vector<char> &keep)
{
  std::vector<std::vector<std::uint32_t>> incident (m.vertices.size ());
  for (std::size_t i = 0; i < m.faces.size (); ++i)
    if (keep[i])
      for (int k = 0; k < 3; ++k)
        incident[m.faces[i][k]].push_back (std::uint32_t (i));
  std::size_t marked = 0;
  for (std::size_t v = 0; v < incident.size (); ++v)
  {
    const auto &fs = incident[v];
    if (fs.size () < 2)
      continue;
    // Two faces around v are in one fan when they share an edge (v, w): union by the other vertex w.
    detail::UnionFind fans (fs.size ());
    std::vector<std::pair<std::uint32_t, std::size_t>> other;  // (w, index in fs)
    for (std::size_t j = 0; j < fs.size (); ++j)
      for (int k = 0; k < 3; ++k)
        if (m.faces[fs[j]][k] != v)
          other.emplace_back (m.faces[fs[j]][k], j);
    std::sort (other.begin (), other.end ());
    for (std::size_t j = 1; j < other.size (); ++j)
      if (other[j].first == other[j - 1].first)
        fans.unite (other[j].second, other[j - 1].second);
    std::vector<std::size_t> size (fs.size (), 0);
    for (std::size_t j = 0; j < fs.size (); ++j)
      ++size[fans.find (j)];
    const std::size_t largest = std::size_t (std::max_element (size.begin (), size.end ()) - size.begin ());
    if (size[largest] == fs.size ())
      continue;
    for (std::size_t j = 0; j < fs.size (); ++j)
      if (fans.find (j) != largest && keep[fs[j]])
      {
        keep[fs[j]] = 0;
        ++marked;
      }
  }
  return marked;
}
} // namespace

MeshTrimReport
trimMeshToPoints (pcl::PolygonMesh &mesh, const PointMatrix &points, double max_distance)
{
  if (points.rows () == 0)
    throw std::invalid_argument ("trimming a mesh to the data needs points");
  if (!(max_distance > 0) || !std::isfinite (max_distance))
    throw std::invalid_argument ("the trimming distance must be positive and finite");
  MeshTrimReport rep;
  rep.max_distance = max_distance;
  const TriangleMesh in = TriangleMesh::fromPolygonMesh (mesh, true);
  if (in.faces.empty ())
    return rep;
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
  cloud->resize (std::size_t (points.rows ()));
  for (Eigen::Index i = 0; i < points.rows (); ++i)
    (*cloud)[std::size_t (i)] = pcl::PointXYZ (points (i, 0), points (i, 1), points (i, 2));
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud (cloud);
  const float limit = float (max_distance * max_distance);
  std::vector<int> index (1);
  std::vector<float> sq (1);
  std::vector<char> keep (in.faces.size (), 1);
  for (std::size_t i = 0; i < in.faces.size (); ++i)
  {
    const auto &f = in.faces[i];
    const Eigen::Vector3d c = (in.vertex (f[0]) + in.vertex (f[1]) + in.vertex (f[2])) / 3.0;
    const pcl::PointXYZ q (float (c.x ()), float (c.y ()), float (c.z ()));
    keep[i] = tree.nearestKSearch (q, 1, index, sq) >= 1 && sq[0] <= limit;
    rep.faces_removed += !keep[i];
  }
  if (rep.faces_removed == 0)
  {
    rep.faces_kept = in.faces.size ();
    return rep;
  }
  // Where the cut passes next to a vertex it can leave two fans touching only there; the smaller ones go (a few
  // faces at the rim), so the open mesh is a manifold with boundary. A removal can leave another such vertex: repeat.
  for (int pass = 0; pass < 4; ++pass)
  {
    const std::size_t marked = markSmallerFans (in, keep);
    rep.faces_removed += marked;
    rep.non_manifold_faces_removed += marked;
    if (marked == 0)
      break;
  }
  const TriangleMesh out = keptFaces (in, keep);
  rep.faces_kept = out.faces.size ();
  mesh = out.toPolygonMesh (mesh.header);
  return rep;
}

} // namespace pcl_neural_sdf
