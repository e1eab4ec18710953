// Internal: the exact Euclidean distance transform of a node grid (x fastest) and the line iteration it is built on,
// shared by the grid learner's warm start (signed distances of its inside) and the mesh phantom's far field.
#pragma once

#ifdef _OPENMP
#include <omp.h>
#endif

#include <array>
#include <cstddef>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
/** Calls fn (scratch, start, stride) for the first node of every line of nodes along axis a (x fastest), on
  * `threads` threads (0 = all cores): concurrently for different lines, each thread with its own default-constructed
  * Scratch (the line buffers). The lines of one axis are independent, so the result is the serial one. */
template <typename Scratch, typename Fn>
void
forEachLineParallel (const std::array<int, 3> &dims, int a, int threads, Fn &&fn)
{
  const std::size_t strides[3] = {1, std::size_t (dims[0]), std::size_t (dims[0]) * dims[1]};
  // Consecutive lines one node apart along the lowest other axis (x, or y for the x lines): a thread's next line
  // then reads the cache lines its last one loaded. Taking z next for the y lines put them a plane apart, and the
  // y pass of a 56 M-node lattice took twice the time of the x and z passes.
  const int b = a == 0 ? 1 : 0, c = a == 2 ? 1 : 2;
  const long lines = long (dims[b]) * dims[c];
#ifdef _OPENMP  // the library is built with OpenMP; a test that includes this header need not be
#pragma omp parallel num_threads(threads > 0 ? threads : omp_get_num_procs ())
#else
  (void) threads;
#endif
  {
    Scratch scratch;
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
    for (long l = 0; l < lines; ++l)
      fn (scratch, std::size_t (l % dims[b]) * strides[b] + std::size_t (l / dims[b]) * strides[c], strides[a]);
  }
}

/** Exact squared Euclidean distance transform (Felzenszwalb & Huttenlocher, linear time) of a binary grid, in cells²:
  * for every node, the squared distance to the nearest node with `feature` set (with `complement`: not set; a large
  * value where there is none). `threads` as forEachLineParallel. */
std::vector<float> squaredDistanceTransform (const std::vector<unsigned char> &feature, const std::array<int, 3> &dims,
                                             int threads = 0, bool complement = false);
} // namespace detail
} // namespace pcl_neural_sdf
