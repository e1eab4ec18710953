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
  TriangleMesh out;
  out.vertices = mesh.vertices;
  for (const auto &f : mesh.faces)
    if (keep[label[f[0]]])
      out.faces.push_back (f);
  return weldMesh (out).toPolygonMesh (input.header);  // drops the vertices of the other components
}
} // namespace pcl_neural_sdf
