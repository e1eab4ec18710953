#include <pcl_neural_sdf/filters/voxel_occupancy.h>
#include <pcl_neural_sdf/io/volume_io.h>
#include "io/printable.h"
#include "mesh/distance_transform.h"
#include "mesh/large_buffer.h"
#include <pcl_neural_sdf/mesh/memory_limit.h>

#include <pcl/point_types.h>


#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
/** The centres of the voxels where keep (i, j, k) holds, x fastest: counted first, so the millions of a large
  * volume's are written once into a buffer of their size. */
template <typename Keep>
std::vector<Eigen::Vector3d>
selectedCentres (const OccupancyVolume &v, const Keep &keep)
{
  std::size_t count = 0;
  for (int k = 0; k < v.dims.z (); ++k)
    for (int j = 0; j < v.dims.y (); ++j)
      for (int i = 0; i < v.dims.x (); ++i)
        count += keep (i, j, k);
  std::vector<Eigen::Vector3d> out;
  out.reserve (count);
  detail::adviseHugePages (out.data (), count * sizeof (Eigen::Vector3d));
  for (int k = 0; k < v.dims.z (); ++k)
    for (int j = 0; j < v.dims.y (); ++j)
      for (int i = 0; i < v.dims.x (); ++i)
        if (keep (i, j, k))
          out.push_back (v.centre (i, j, k));
  return out;
}
} // namespace

std::vector<Eigen::Vector3d>
OccupancyVolume::occupiedCentres (std::uint32_t min_count, bool boundary_only) const
{
  const auto keep = [&] (int i, int j, int k) {
    return counts[index (i, j, k)] >= min_count && (!boundary_only || isBoundary (i, j, k, min_count));
  };
  return selectedCentres (*this, keep);
}

std::vector<unsigned char>
OccupancyVolume::occupiedShellMask (std::uint32_t min_count, int depth) const
{
  std::vector<unsigned char> in = detail::largeVector<unsigned char> (counts.size ());
  if (depth < 1)
  {
    for (std::size_t v = 0; v < counts.size (); ++v)
      in[v] = counts[v] >= min_count;
    return in;
  }
  // The squared distance of every voxel centre to the nearest empty voxel's (exact; the volume's margin is empty).
  for (std::size_t v = 0; v < counts.size (); ++v)
    in[v] = counts[v] < min_count;
  const std::vector<float> d2 = detail::squaredDistanceTransform (in, {{dims.x (), dims.y (), dims.z ()}});
  for (std::size_t v = 0; v < counts.size (); ++v)
    in[v] = counts[v] >= min_count && d2[v] <= float (depth) * float (depth);
  return in;
}

std::vector<Eigen::Vector3d>
OccupancyVolume::occupiedShell (std::uint32_t min_count, int depth) const
{
  const std::vector<unsigned char> in = occupiedShellMask (min_count, depth);
  return selectedCentres (*this, [&] (int i, int j, int k) { return in[index (i, j, k)] != 0; });
}

bool
OccupancyVolume::isBoundary (int i, int j, int k, std::uint32_t min_count) const
{
  if (count (i, j, k) < min_count)
    return false;
  return count (i - 1, j, k) < min_count || count (i + 1, j, k) < min_count || count (i, j - 1, k) < min_count ||
         count (i, j + 1, k) < min_count || count (i, j, k - 1) < min_count || count (i, j, k + 1) < min_count;
}

OccupancyVolume
OccupancyVolume::fromPoints (const std::vector<Eigen::Vector3f> &points, double spacing, const Eigen::Vector3d &grid_origin)
{
  if (!(spacing > 0))
    throw std::invalid_argument ("voxel size must be > 0");
  if (points.empty ())
    throw std::invalid_argument ("no points to voxelise");
  Eigen::Vector3i lo = Eigen::Vector3i::Constant (std::numeric_limits<int>::max ());
  Eigen::Vector3i hi = Eigen::Vector3i::Constant (std::numeric_limits<int>::min ());
  std::vector<Eigen::Vector3i> idx (points.size ());
  for (std::size_t n = 0; n < points.size (); ++n)
  {
    if (!points[n].allFinite ())
      throw std::invalid_argument ("non-finite point coordinates");
    const Eigen::Vector3d q = (points[n].cast<double> () - grid_origin) / spacing;
    if (!(q.cwiseAbs ().maxCoeff () < double (1 << 29)))  // int voxel indices (and their differences) stay exact
      throw std::invalid_argument ("a point lies " + printableNumber (q.cwiseAbs ().maxCoeff () * spacing) +
                                   " mm from the grid origin, beyond the voxel grid's reach: a wrong transform or unit?");
    idx[n] = Eigen::Vector3i (int (std::floor (q.x ())), int (std::floor (q.y ())), int (std::floor (q.z ())));
    lo = lo.cwiseMin (idx[n]);
    hi = hi.cwiseMax (idx[n]);
  }
  OccupancyVolume v;
  v.spacing = spacing;
  v.grid_origin = grid_origin;
  v.first_index = lo - Eigen::Vector3i::Ones ();  // one empty voxel of margin on every side
  v.dims = hi - lo + Eigen::Vector3i::Constant (3);
  const double cells = double (v.dims.x ()) * v.dims.y () * v.dims.z ();
  if (cells > kMaxVoxels)
    throw std::invalid_argument ("the voxel grid would have " + std::to_string (v.dims.x ()) + " x " + std::to_string (v.dims.y ()) +
                                 " x " + std::to_string (v.dims.z ()) + " voxels of " + std::to_string (spacing) +
                                 " mm, more than 2^28: a wrong unit or transform, or use a larger voxel size");
  checkMemory (4 * cells + 1.0 * cells, "the voxel grid of " + std::to_string (v.dims.x ()) + " x " +
                   std::to_string (v.dims.y ()) + " x " + std::to_string (v.dims.z ()) + " voxels",
               "use a larger voxel size (-grid)");
  v.counts.assign (std::size_t (cells), 0);
  for (const auto &i : idx)
  {
    const Eigen::Vector3i l = i - v.first_index;
    ++v.counts[v.index (l.x (), l.y (), l.z ())];
  }
  return v;
}

std::size_t
OccupancyVolume::removeSmallComponents (std::uint32_t min_count, std::size_t min_voxels)
{
  if (min_voxels < 2)
    return 0;
  // The occupied voxels as runs along x, each x line's runs together; runs joined (union-find) with the overlapping
  // runs of the four lines after theirs that touch them (26-connected: x ranges within one voxel). Two runs of one
  // line never touch. A 240 mm bone's 7.8 M voxels: 1.1 s as a voxel-by-voxel flood, a tenth of it as runs.
  struct Run
  {
    int x0, x1;
  };
  const int nx = dims.x (), ny = dims.y (), nz = dims.z ();
  const std::size_t lines = std::size_t (ny) * std::size_t (nz);
  std::vector<std::size_t> first (lines + 1, 0);
  std::vector<Run> runs;
  for (std::size_t l = 0; l < lines; ++l)
  {
    first[l] = runs.size ();
    const std::uint32_t *c = counts.data () + l * std::size_t (nx);
    for (int x = 0; x < nx; ++x)
      if (c[x] >= min_count)
      {
        const int x0 = x;
        while (x + 1 < nx && c[x + 1] >= min_count)
          ++x;
        runs.push_back (Run{x0, x});
      }
  }
  first[lines] = runs.size ();
  // A volume has at most 2^28 voxels (kMaxVoxels), so half as many runs: 32-bit numbers.
  std::vector<std::uint32_t> parent (runs.size ());
  for (std::size_t r = 0; r < runs.size (); ++r)
    parent[r] = std::uint32_t (r);
  const auto root = [&] (std::uint32_t r) {
    while (parent[r] != r)
      r = parent[r] = parent[parent[r]];
    return r;
  };
  const auto join = [&] (std::size_t a, std::size_t b) {
    const std::uint32_t ra = root (std::uint32_t (a)), rb = root (std::uint32_t (b));
    if (ra != rb)
      parent[std::max (ra, rb)] = std::min (ra, rb);
  };
  const int next[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};  // (dy, dz) of the lines after a line
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
    {
      const std::size_t l = std::size_t (k) * std::size_t (ny) + std::size_t (j);
      if (first[l] == first[l + 1])
        continue;
      for (const auto &d : next)
      {
        const int jj = j + d[0], kk = k + d[1];
        if (jj < 0 || jj >= ny || kk >= nz)
          continue;
        const std::size_t m = std::size_t (kk) * std::size_t (ny) + std::size_t (jj);
        // Both lines' runs ascend in x: walk them together.
        std::size_t a = first[l], b = first[m];
        while (a < first[l + 1] && b < first[m + 1])
        {
          if (runs[a].x0 <= runs[b].x1 + 1 && runs[b].x0 <= runs[a].x1 + 1)
            join (a, b);
          if (runs[a].x1 < runs[b].x1)
            ++a;
          else
            ++b;
        }
      }
    }
  std::vector<std::uint32_t> size (runs.size (), 0);
  for (std::size_t r = 0; r < runs.size (); ++r)
    size[root (std::uint32_t (r))] += std::uint32_t (runs[r].x1 - runs[r].x0 + 1);
  std::size_t removed = 0;
  for (std::size_t l = 0; l < lines; ++l)
    for (std::size_t r = first[l]; r < first[l + 1]; ++r)
      if (size[root (std::uint32_t (r))] < min_voxels)
      {
        std::uint32_t *c = counts.data () + l * std::size_t (nx);
        std::fill (c + runs[r].x0, c + runs[r].x1 + 1, 0u);
        removed += std::size_t (runs[r].x1 - runs[r].x0 + 1);
      }
  return removed;
}

void
OccupancyVolume::write (const std::string &path) const
{
  writeCountVolume (path, CountVolumeView{dims, spacing, centre (0, 0, 0), counts}, "occupancy");
}
} // namespace pcl_neural_sdf

template class pcl::VoxelGridOccupancy<pcl::PointXYZ>;
template class pcl::VoxelGridOccupancy<pcl::PointXYZI>;
