#include <pcl_neural_sdf/mesh/components.h>
#include <pcl_neural_sdf/mesh/weld.h>
#include "mesh/union_find.h"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

namespace pcl_neural_sdf
{
using detail::UnionFind;

namespace
{
/** The faces of the components marked in `keep` (by their label), welded so that the other components' vertices go. */
pcl::PolygonMesh
keptComponents (const TriangleMesh &mesh, const std::vector<long> &label, const std::vector<char> &keep,
                const pcl::PCLHeader &header)
{
  TriangleMesh out;
  out.vertices = mesh.vertices;
  for (const auto &f : mesh.faces)
    if (keep[label[f[0]]])
      out.faces.push_back (f);
  return weldMesh (out).toPolygonMesh (header);
}
} // namespace

std::vector<long>
componentLabels (const TriangleMesh &mesh, std::size_t &count)
{
  const std::size_t n = mesh.vertices.size ();
  UnionFind uf (n);
  std::vector<char> used (n, 0);
  for (const auto &f : mesh.faces)
    for (int c = 0; c < 3; ++c)
    {
      used[f[c]] = 1;
      if (c > 0)
        uf.unite (f[c - 1], f[c]);
    }
  std::vector<long> label (n, -1);
  std::unordered_map<std::size_t, long> of_root;
  for (std::size_t i = 0; i < n; ++i)
    if (used[i])
      label[i] = of_root.emplace (uf.find (i), static_cast<long> (of_root.size ())).first->second;
  count = of_root.size ();
  return label;
}

pcl::PolygonMesh
largestComponents (const pcl::PolygonMesh &input, std::size_t count, double weld_tolerance)
{
  const TriangleMesh mesh = weldMesh (TriangleMesh::fromPolygonMesh (input, true), weld_tolerance);
  std::size_t components = 0;
  const std::vector<long> label = componentLabels (mesh, components);
  std::vector<std::size_t> faces (components, 0);
  for (const auto &f : mesh.faces)
    ++faces[label[f[0]]];
  std::vector<std::size_t> order (faces.size ());
  std::iota (order.begin (), order.end (), 0);
  std::stable_sort (order.begin (), order.end (), [&] (std::size_t a, std::size_t b) { return faces[a] > faces[b]; });
  std::vector<char> keep (faces.size (), 0);
  for (std::size_t i = 0; i < std::min (count, order.size ()); ++i)
    keep[order[i]] = 1;
  return keptComponents (mesh, label, keep, input.header);
}

std::size_t
removeSmallComponents (pcl::PolygonMesh &mesh, double min_volume, std::size_t *faces_removed)
{
  if (faces_removed)
    *faces_removed = 0;
  if (!(min_volume > 0) || mesh.polygons.empty ())
    return 0;
  const TriangleMesh tm = TriangleMesh::fromPolygonMesh (mesh, true);
  std::size_t components = 0;
  const std::vector<long> label = componentLabels (tm, components);
  // Volumes relative to a vertex of each piece: a crumb's 0.1 mm³ is not lost in products of coordinates of 100 mm.
  std::vector<double> volume (components, 0.0);
  std::vector<long> reference (components, -1);
  for (const auto &f : tm.faces)
  {
    const long c = label[f[0]];
    if (reference[c] < 0)
      reference[c] = long (f[0]);
    const Eigen::Vector3d o = tm.vertex (std::size_t (reference[c]));
    volume[c] += (tm.vertex (f[0]) - o).dot ((tm.vertex (f[1]) - o).cross (tm.vertex (f[2]) - o)) / 6.0;
  }
  std::vector<char> keep (components);
  std::size_t removed = 0;
  for (std::size_t c = 0; c < components; ++c)
  {
    keep[c] = std::fabs (volume[c]) >= min_volume;
    removed += !keep[c];
  }
  if (removed == 0)
    return 0;
  if (faces_removed)
    for (const auto &f : tm.faces)
      *faces_removed += !keep[label[f[0]]];
  mesh = keptComponents (tm, label, keep, mesh.header);
  return removed;
}
} // namespace pcl_neural_sdf
