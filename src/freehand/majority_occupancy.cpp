#include <pcl_neural_sdf/freehand/majority_occupancy.h>
#include "io/printable.h"
#include "mesh/large_buffer.h"
#include <pcl_neural_sdf/mesh/memory_limit.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace pcl_neural_sdf
{
namespace
{
/** The vote over `frames` frames: frame f maps by matrix (f), votes with the pixels of region (f) and calls
  * mask_pixels (f, fn) with fn (x, y) for each of its mask pixels. */
template <typename Matrix, typename Region, typename MaskPixels>
OccupancyVolume
vote (std::size_t frames, const Matrix &matrix, const Region &region, const MaskPixels &mask_pixels, double voxel)
{
  // The grid spans every frame's region (a planar rectangle: its corners bound it), one empty voxel of margin;
  // pixels are counted straight into it (millions: no point lists).
  Eigen::Vector3i lo = Eigen::Vector3i::Constant (std::numeric_limits<int>::max ()), hi = -lo;
  auto cell = [&] (const Eigen::Vector3d &pt) {
    return Eigen::Vector3i (int (std::floor (pt.x () / voxel)), int (std::floor (pt.y () / voxel)), int (std::floor (pt.z () / voxel)));
  };
  for (std::size_t f = 0; f < frames; ++f)
  {
    const Eigen::Vector4i &box = region (f);
    if (box[2] < box[0])
      continue;
    for (int c = 0; c < 4; ++c)
    {
      const Eigen::Vector3d corner = imageToFrame (matrix (f), Eigen::Vector2d (box[(c & 1) ? 2 : 0], box[(c & 2) ? 3 : 1]));
      // Int voxel indices (and their differences) stay exact; every pixel lies inside its frame's corners.
      if (!(corner.cwiseAbs ().maxCoeff () / voxel < double (1 << 29)))
        throw std::invalid_argument ("majority-vote occupancy: frame " + std::to_string (f) + "'s image corner lies " +
                                     printableNumber (corner.cwiseAbs ().maxCoeff ()) + " mm from the origin, beyond the voxel grid's reach: a wrong transform or unit?");
      const Eigen::Vector3i g = cell (corner);
      lo = lo.cwiseMin (g);
      hi = hi.cwiseMax (g);
    }
  }
  OccupancyVolume v;
  v.spacing = voxel;
  if ((hi.array () < lo.array ()).any ())
    return v;
  v.first_index = lo - Eigen::Vector3i::Ones ();
  v.dims = hi - lo + Eigen::Vector3i::Constant (3);
  if (double (v.dims.x ()) * v.dims.y () * v.dims.z () > OccupancyVolume::kMaxVoxels)
    throw std::invalid_argument ("majority-vote occupancy: the frames span " + std::to_string (v.dims.x ()) + " x " +
                                 std::to_string (v.dims.y ()) + " x " + std::to_string (v.dims.z ()) + " voxels of " +
                                 std::to_string (voxel) + " mm, more than 2^28: tracking jumps, a wrong unit or transform, "
                                 "or use a larger voxel size");
  // Two counts per voxel here, one byte more where small pieces are removed.
  checkMemory (9.0 * v.dims.x () * v.dims.y () * v.dims.z (), "the majority-vote grid of " + std::to_string (v.dims.x ()) +
                   " x " + std::to_string (v.dims.y ()) + " x " + std::to_string (v.dims.z ()) + " voxels",
               "use a larger voxel size (-grid)");
  detail::assignLarge<std::uint32_t> (v.counts, std::size_t (v.dims.x ()) * v.dims.y () * v.dims.z (), 0);
  std::vector<std::uint32_t> in = detail::largeVector<std::uint32_t> (v.counts.size (), 0);
  // The voxel of a pixel, clamped into the grid (scalar: this runs for every pixel of every frame's region).
  const int fx = v.first_index.x (), fy = v.first_index.y (), fz = v.first_index.z ();
  const int mx = v.dims.x () - 1, my = v.dims.y () - 1, mz = v.dims.z () - 1;
  const std::size_t sy = std::size_t (v.dims.x ()), sz = std::size_t (v.dims.x ()) * v.dims.y ();
  auto bin = [&] (const Eigen::Vector3d &pt) {
    const int i = std::min (mx, std::max (0, int (std::floor (pt.x () / voxel)) - fx));
    const int j = std::min (my, std::max (0, int (std::floor (pt.y () / voxel)) - fy));
    const int k = std::min (mz, std::max (0, int (std::floor (pt.z () / voxel)) - fz));
    return std::size_t (i) + sy * std::size_t (j) + sz * std::size_t (k);
  };
  // Frames on all cores: the counts are sums of integers, the same in any order.
  std::uint32_t *const in_counts = in.data (), *const all_counts = v.counts.data ();
#pragma omp parallel for schedule(dynamic, 2)
  for (std::ptrdiff_t fi = 0; fi < std::ptrdiff_t (frames); ++fi)
  {
    const std::size_t f = std::size_t (fi);
    const Eigen::Matrix4d &a = matrix (f);
    mask_pixels (f, [&] (int x, int y) {
      const std::size_t b = bin (imageToFrame (a, Eigen::Vector2d (x, y)));
#pragma omp atomic
      ++in_counts[b];
    });
    const Eigen::Vector4i &box = region (f);
    const Eigen::Vector3d du = a.block<3, 1> (0, 0);
    for (int y = box[1]; y <= box[3]; ++y)
    {
      Eigen::Vector3d pt = imageToFrame (a, Eigen::Vector2d (box[0], y));
      // Consecutive pixels mostly share a voxel: count a run of them once.
      std::size_t last = bin (pt), run = 0;
      for (int x = box[0]; x <= box[2]; ++x, pt += du)
      {
        const std::size_t b = bin (pt);
        if (b != last)
        {
#pragma omp atomic
          all_counts[last] += std::uint32_t (run);
          last = b;
          run = 0;
        }
        ++run;
      }
#pragma omp atomic
      all_counts[last] += std::uint32_t (run);
    }
  }
  for (std::size_t k = 0; k < in.size (); ++k)
    v.counts[k] = 2 * in[k] > v.counts[k] ? 1 : 0;
  return v;
}

Eigen::Vector4i
grownBox (Eigen::Vector4i box, int w, int h, const Eigen::Matrix4d &i2p, double margin_mm)
{
  const double pixel_mm = std::min (i2p.block<3, 1> (0, 0).norm (), i2p.block<3, 1> (0, 1).norm ());
  const int margin = pixel_mm > 0 ? int (std::ceil (margin_mm / pixel_mm)) : 0;
  return Eigen::Vector4i (std::max (0, box[0] - margin), std::max (0, box[1] - margin), std::min (w - 1, box[2] + margin),
                          std::min (h - 1, box[3] + margin));
}
} // namespace

OccupancyVolume
majorityVoteOccupancy (const std::vector<Eigen::Matrix4d> &image_to_output, const std::vector<std::vector<Eigen::Vector2d>> &pixels,
                       const std::vector<Eigen::Vector4i> &regions, double voxel)
{
  if (!(voxel > 0) || pixels.size () != image_to_output.size () || regions.size () != image_to_output.size ())
    throw std::invalid_argument ("majority-vote occupancy: the voxel must be > 0 and every frame needs a matrix, pixels and a region");
  return vote (
      image_to_output.size (), [&] (std::size_t f) -> const Eigen::Matrix4d & { return image_to_output[f]; },
      [&] (std::size_t f) -> const Eigen::Vector4i & { return regions[f]; },
      [&] (std::size_t f, const auto &fn) {
        for (const auto &px : pixels[f])
          fn (px.x (), px.y ());
      },
      voxel);
}

Eigen::Vector4i
voteRegion (const std::vector<Eigen::Vector2d> &px, int w, int h, const Eigen::Matrix4d &i2p, double margin_mm)
{
  Eigen::Vector4i box (w, h, -1, -1);
  if (px.empty ())
    return box;
  for (const auto &q : px)
    box = Eigen::Vector4i (std::min (box[0], int (q.x ())), std::min (box[1], int (q.y ())), std::max (box[2], int (q.x ())),
                           std::max (box[3], int (q.y ())));
  return grownBox (box, w, h, i2p, margin_mm);
}

OccupancyVolume
majorityVoteOccupancy (const MaskToPointCloud::SequenceRuns &runs, int width, int height, const Eigen::Matrix4d &image_to_probe,
                       double voxel, double margin_mm)
{
  if (!(voxel > 0))
    throw std::invalid_argument ("majority-vote occupancy: the voxel must be > 0");
  std::vector<const MaskToPointCloud::FrameRuns *> used;
  std::vector<Eigen::Vector4i> regions;
  for (const auto &f : runs.frames)
  {
    if (f.runs.empty ())
      continue;
    Eigen::Vector4i box (width, height, -1, -1);
    for (const auto &r : f.runs)
      box = Eigen::Vector4i (std::min (box[0], r.x0), std::min (box[1], r.y), std::max (box[2], r.x1), std::max (box[3], r.y));
    regions.push_back (grownBox (box, width, height, image_to_probe, margin_mm));
    used.push_back (&f);
  }
  if (used.empty ())
    throw std::invalid_argument ("majority-vote occupancy: no frame has a usable transform and a mask pixel");
  return vote (
      used.size (), [&] (std::size_t f) -> const Eigen::Matrix4d & { return used[f]->image_to_output; },
      [&] (std::size_t f) -> const Eigen::Vector4i & { return regions[f]; },
      [&] (std::size_t f, const auto &fn) {
        for (const auto &r : used[f]->runs)
          for (int x = r.x0; x <= r.x1; ++x)
            fn (x, r.y);
      },
      voxel);
}

OccupancyVolume
majorityVoteOccupancy (const TrackedSequence &seq, const MaskToPointCloud &mapper, double voxel, double margin_mm)
{
  return majorityVoteOccupancy (mapper.runs (seq), seq.width, seq.height, mapper.getImageToProbe (), voxel, margin_mm);
}
} // namespace pcl_neural_sdf
