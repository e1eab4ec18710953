// Internal: 6-connected flood fills over a regular grid of nodes (x fastest), shared by the grid learner's warm start
// (what the box border reaches through unoccupied nodes) and the mesher's cavity filling.
#pragma once

#include "mesh/large_buffer.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
/** Sets `reached` to `mark` (non-zero) at every unreached node 6-connected to the nodes on `stack` through nodes where
  * passable (node) holds; the stack's own nodes must be marked already. Empties the stack. */
template <class Passable>
void
floodFill (const std::array<std::int64_t, 3> &dims, std::vector<std::int64_t> &stack, std::vector<unsigned char> &reached,
           const Passable &passable, unsigned char mark = 1)
{
  const std::int64_t step[3] = {1, dims[0], dims[0] * dims[1]};
  while (!stack.empty ())
  {
    const std::int64_t node = stack.back ();
    stack.pop_back ();
    const std::int64_t ijk[3] = {node % dims[0], (node / dims[0]) % dims[1], node / step[2]};
    for (int a = 0; a < 3; ++a)
      for (int sgn = -1; sgn <= 1; sgn += 2)
      {
        const std::int64_t x = ijk[a] + sgn;
        if (x < 0 || x >= dims[a])
          continue;
        const std::int64_t nb = node + sgn * step[a];
        if (!reached[nb] && passable (nb))
        {
          reached[nb] = mark;
          stack.push_back (nb);
        }
      }
  }
}

/** The nodes the box border reaches through passable nodes (6-connected): 1 there, 0 elsewhere. A scanline fill:
  * each step fills a whole run of passable nodes along x and seeds the runs it touches in the four neighbouring rows
  * (the same nodes as a node-by-node flood; on a 56 M-node lattice 5× fewer stack operations and sequential access). */
template <class Passable>
std::vector<unsigned char>
floodFromBorder (const std::array<std::int64_t, 3> &dims, const Passable &passable)
{
  const std::int64_t nx = dims[0], ny = dims[1], nz = dims[2];
  std::vector<unsigned char> reached = largeVector<unsigned char> (std::size_t (nx * ny * nz), 0);
  std::vector<std::array<std::int64_t, 2>> stack;  // x, row (= j + ny·k)
  const auto open = [&] (std::int64_t node) { return !reached[std::size_t (node)] && passable (node); };
  const auto fill = [&] (std::int64_t x, std::int64_t row) {
    const std::int64_t base = row * nx;
    if (!open (base + x))
      return;
    std::int64_t l = x, r = x;
    while (l > 0 && open (base + l - 1))
      --l;
    while (r + 1 < nx && open (base + r + 1))
      ++r;
    std::fill (reached.begin () + (base + l), reached.begin () + (base + r + 1), 1);
    const std::int64_t j = row % ny, k = row / ny;
    for (const std::int64_t next : {j > 0 ? row - 1 : -1, j + 1 < ny ? row + 1 : -1, k > 0 ? row - ny : -1,
                                    k + 1 < nz ? row + ny : -1})
    {
      if (next < 0)
        continue;
      bool in_run = false;
      for (std::int64_t i = l; i <= r; ++i)
      {
        const bool o = open (next * nx + i);
        if (o && !in_run)
          stack.push_back ({i, next});
        in_run = o;
      }
    }
  };
  const auto drain = [&] {
    while (!stack.empty ())
    {
      const auto seed = stack.back ();
      stack.pop_back ();
      fill (seed[0], seed[1]);
    }
  };
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j)
    {
      const std::int64_t row = j + ny * k;
      if (j == 0 || k == 0 || j == ny - 1 || k == nz - 1)
        for (std::int64_t i = 0; i < nx; ++i)
          fill (i, row), drain ();
      else
      {
        fill (0, row), drain ();
        fill (nx - 1, row), drain ();
      }
    }
  return reached;
}
} // namespace detail
} // namespace pcl_neural_sdf
