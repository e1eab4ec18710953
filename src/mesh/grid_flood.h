// Internal: 6-connected flood fills over a regular grid of nodes (x fastest), shared by the grid learner's warm start
// (what the box border reaches through unoccupied nodes) and the mesher's cavity filling.
#pragma once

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

/** The nodes the box border reaches through passable nodes (6-connected): 1 there, 0 elsewhere. */
template <class Passable>
std::vector<unsigned char>
floodFromBorder (const std::array<std::int64_t, 3> &dims, const Passable &passable)
{
  std::vector<unsigned char> reached (std::size_t (dims[0] * dims[1] * dims[2]), 0);
  std::vector<std::int64_t> stack;
  for (std::int64_t k = 0; k < dims[2]; ++k)
    for (std::int64_t j = 0; j < dims[1]; ++j)
      for (std::int64_t i = 0; i < dims[0]; ++i)
        if (i == 0 || j == 0 || k == 0 || i == dims[0] - 1 || j == dims[1] - 1 || k == dims[2] - 1)
        {
          const std::int64_t node = i + dims[0] * (j + dims[1] * k);
          if (!reached[node] && passable (node))
          {
            reached[node] = 1;
            stack.push_back (node);
          }
        }
  floodFill (dims, stack, reached, passable);
  return reached;
}
} // namespace detail
} // namespace pcl_neural_sdf
