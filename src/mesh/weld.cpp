#include <pcl_neural_sdf/mesh/weld.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

namespace pcl_neural_sdf
{
pcl::PolygonMesh
weldMesh (const pcl::PolygonMesh &mesh, double weld_tolerance, std::size_t *merged, std::size_t *degenerate)
{
  return weldMesh (TriangleMesh::fromPolygonMesh (mesh, true), weld_tolerance, merged, degenerate).toPolygonMesh (mesh.header);
}

TriangleMesh
weldMesh (const TriangleMesh &mesh, double weld_tolerance, std::size_t *merged, std::size_t *degenerate)
{
  const pcl::PointCloud<pcl::PointXYZ> &cloud = mesh.vertices;
  const std::size_t n = cloud.size ();

  // Weld: vertices in the same cell of a grid of size tolerance (or at identical positions) merge.
  // Each vertex maps to the first vertex with its key: sorted by (key, index), a run of equal keys maps to its head
  // (a std::map of the keys took 0.2–0.5 s for the 10⁶ vertices of a 240 mm bone's lattice surface).
  std::vector<std::uint32_t> remap (n);
  std::size_t n_merged = 0;
  {
    std::vector<std::pair<std::array<std::int64_t, 3>, std::uint32_t>> keyed (n);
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
      keyed[i] = {key, static_cast<std::uint32_t> (i)};
    }
    std::sort (keyed.begin (), keyed.end ());
    for (std::size_t a = 0; a < n;)
    {
      std::size_t b = a + 1;
      while (b < n && keyed[b].first == keyed[a].first)
        ++b;
      for (std::size_t c = a; c < b; ++c)
        remap[keyed[c].second] = keyed[a].second;
      n_merged += b - a - 1;
      a = b;
    }
  }
  std::vector<std::array<std::uint32_t, 3>> tris;
  tris.reserve (mesh.faces.size ());
  std::size_t n_degenerate = 0;
  for (const auto &face : mesh.faces)
  {
    const std::array<std::uint32_t, 3> f{remap[face[0]], remap[face[1]], remap[face[2]]};
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2])
    {
      ++n_degenerate;
      continue;
    }
    tris.push_back (f);
  }
  // Compact: keep the vertices faces use, in their original order.
  std::vector<std::int64_t> new_index (n, -1);
  TriangleMesh out;
  for (const auto &f : tris)
    for (auto v : f)
      new_index[v] = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (new_index[i] == 0)
    {
      new_index[i] = static_cast<std::int64_t> (out.vertices.size ());
      out.vertices.push_back (cloud[i]);
    }
  out.faces.resize (tris.size ());
  for (std::size_t t = 0; t < tris.size (); ++t)
    for (int c = 0; c < 3; ++c)
      out.faces[t][c] = std::uint32_t (new_index[tris[t][c]]);
  if (merged)
    *merged = n_merged;
  if (degenerate)
    *degenerate = n_degenerate;
  return out;
}
} // namespace pcl_neural_sdf
