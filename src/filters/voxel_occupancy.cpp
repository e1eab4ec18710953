#include <pcl_neural_sdf/filters/voxel_occupancy.h>
#include <pcl_neural_sdf/io/volume_io.h>
#include "io/printable.h"
#include "mesh/distance_transform.h"
#include "mesh/large_buffer.h"
#include <pcl_neural_sdf/mesh/memory_limit.h>

#include <pcl/point_types.h>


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

std::vector<Eigen::Vector3d>
OccupancyVolume::occupiedShell (std::uint32_t min_count, int depth) const
{
  if (depth < 1)
    return occupiedCentres (min_count, false);
  // The squared distance of every voxel centre to the nearest empty voxel's (exact; the volume's margin is empty).
  std::vector<unsigned char> empty = detail::largeVector<unsigned char> (counts.size ());
  for (std::size_t v = 0; v < counts.size (); ++v)
    empty[v] = counts[v] < min_count;
  const std::vector<float> d2 = detail::squaredDistanceTransform (empty, {{dims.x (), dims.y (), dims.z ()}});
  std::vector<unsigned char> near = detail::largeVector<unsigned char> (counts.size ());
  for (std::size_t v = 0; v < counts.size (); ++v)
    near[v] = d2[v] <= float (depth) * float (depth);
  return selectedCentres (*this, [&] (int i, int j, int k) { return counts[index (i, j, k)] >= min_count && near[index (i, j, k)]; });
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
  std::vector<std::uint8_t> seen = detail::largeVector<std::uint8_t> (counts.size (), 0);
  std::vector<std::size_t> component, stack;
  std::size_t removed = 0;
  for (std::size_t start = 0; start < counts.size (); ++start)
  {
    if (seen[start] || counts[start] < min_count)
      continue;
    component.clear ();
    stack.assign (1, start);
    seen[start] = 1;
    while (!stack.empty ())
    {
      const std::size_t c = stack.back ();
      stack.pop_back ();
      component.push_back (c);
      const int i = int (c % dims.x ()), j = int ((c / dims.x ()) % dims.y ()), k = int (c / (std::size_t (dims.x ()) * dims.y ()));
      for (int dk = -1; dk <= 1; ++dk)
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di)
          {
            const int a = i + di, b = j + dj, e = k + dk;
            if (a < 0 || b < 0 || e < 0 || a >= dims.x () || b >= dims.y () || e >= dims.z ())
              continue;
            const std::size_t n = index (a, b, e);
            if (!seen[n] && counts[n] >= min_count)
            {
              seen[n] = 1;
              stack.push_back (n);
            }
          }
    }
    if (component.size () < min_voxels)
    {
      for (std::size_t c : component)
        counts[c] = 0;
      removed += component.size ();
    }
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
