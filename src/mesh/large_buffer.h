// Internal: vectors the size of a lattice or a voxel box (10^7–10^8 elements), backed by 2 MiB pages where the kernel
// allows. Where transparent huge pages are "madvise" (Debian's default) every 4 KiB page of a fresh buffer faults
// once on first touch, and on a virtual machine that fault is dear: a 240 mm bone's warm start allocates a dozen
// 224 MB grids, and its reconstruction took 38.4 s with 4 KiB pages, 27.9 s with huge pages (the same mesh).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace pcl_neural_sdf
{
namespace detail
{
/** Asks the kernel to back the whole 2 MiB pages within [p, p + bytes) with huge pages, before they are touched
  * (a hint: nothing happens where THP is off, always on, or the buffer is small). */
inline void
adviseHugePages (const void *p, std::size_t bytes)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t huge = std::uintptr_t (1) << 21;
  if (bytes < 4 * huge)
    return;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t> (p) + huge - 1) & ~(huge - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t> (p) + bytes) & ~(huge - 1);
  if (end > begin)
    madvise (reinterpret_cast<void *> (begin), end - begin, MADV_HUGEPAGE);
#else
  (void) p;
  (void) bytes;
#endif
}

/** v holds n copies of value, in a buffer advised before it is filled (its old one is freed first). */
template <typename T>
void
assignLarge (std::vector<T> &v, std::size_t n, const T &value = T ())
{
  if (v.capacity () < n)
  {
    std::vector<T> ().swap (v);
    v.reserve (n);
    adviseHugePages (v.data (), n * sizeof (T));
  }
  v.assign (n, value);
}

/** n copies of value (assignLarge). */
template <typename T>
std::vector<T>
largeVector (std::size_t n, const T &value = T ())
{
  std::vector<T> v;
  assignLarge (v, n, value);
  return v;
}

/** A copy of v in an advised buffer. */
template <typename T>
std::vector<T>
largeCopy (const std::vector<T> &v)
{
  std::vector<T> c;
  c.reserve (v.size ());
  adviseHugePages (c.data (), v.size () * sizeof (T));
  c.assign (v.begin (), v.end ());
  return c;
}
} // namespace detail
} // namespace pcl_neural_sdf
