// Internal: disjoint sets with path halving (connected components of meshes and their boundaries).
#pragma once

#include <cstddef>
#include <numeric>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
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
} // namespace detail
} // namespace pcl_neural_sdf
