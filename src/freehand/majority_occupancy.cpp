#include <pcl_neural_sdf/freehand/majority_occupancy.h>
#include "io/printable.h"
#include <pcl_neural_sdf/mesh/memory_limit.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace pcl_neural_sdf
{
OccupancyVolume
majorityVoteOccupancy (const std::vector<Eigen::Matrix4d> &image_to_output, const std::vector<std::vector<Eigen::Vector2d>> &pixels,
                       const std::vector<Eigen::Vector4i> &regions, double voxel)
{
  if (!(voxel > 0) || pixels.size () != image_to_output.size () || regions.size () != image_to_output.size ())
    throw std::invalid_argument ("majority-vote occupancy: the voxel must be > 0 and every frame needs a matrix, pixels and a region");
  // The grid spans every frame's region (a planar rectangle: its corners bound it), one empty voxel of margin;
  // pixels are counted straight into it (millions: no point lists).
  Eigen::Vector3i lo = Eigen::Vector3i::Constant (std::numeric_limits<int>::max ()), hi = -lo;
  auto cell = [&] (const Eigen::Vector3d &pt) {
    return Eigen::Vector3i (int (std::floor (pt.x () / voxel)), int (std::floor (pt.y () / voxel)), int (std::floor (pt.z () / voxel)));
  };
  for (std::size_t f = 0; f < image_to_output.size (); ++f)
  {
    const Eigen::Vector4i &box = regions[f];
    if (box[2] < box[0])
      continue;
    for (int c = 0; c < 4; ++c)
    {
      const Eigen::Vector3d corner = imageToFrame (image_to_output[f], Eigen::Vector2d (box[(c & 1) ? 2 : 0], box[(c & 2) ? 3 : 1]));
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
  v.counts.assign (std::size_t (v.dims.x ()) * v.dims.y () * v.dims.z (), 0);
  std::vector<std::uint32_t> in (v.counts.size (), 0);
  auto bin = [&] (const Eigen::Vector3d &pt) {
    const Eigen::Vector3i l = (cell (pt) - v.first_index).cwiseMax (0).cwiseMin (v.dims - Eigen::Vector3i::Ones ());
    return v.index (l.x (), l.y (), l.z ());
  };
  for (std::size_t f = 0; f < image_to_output.size (); ++f)
  {
    const Eigen::Matrix4d &a = image_to_output[f];
    for (const auto &px : pixels[f])
      ++in[bin (imageToFrame (a, px))];
    const Eigen::Vector4i &box = regions[f];
    const Eigen::Vector3d du = a.block<3, 1> (0, 0);
    for (int y = box[1]; y <= box[3]; ++y)
    {
      Eigen::Vector3d pt = imageToFrame (a, Eigen::Vector2d (box[0], y));
      for (int x = box[0]; x <= box[2]; ++x, pt += du)
        ++v.counts[bin (pt)];
    }
  }
  for (std::size_t k = 0; k < in.size (); ++k)
    v.counts[k] = 2 * in[k] > v.counts[k] ? 1 : 0;
  return v;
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
  const double pixel_mm = std::min (i2p.block<3, 1> (0, 0).norm (), i2p.block<3, 1> (0, 1).norm ());
  const int margin = pixel_mm > 0 ? int (std::ceil (margin_mm / pixel_mm)) : 0;
  return Eigen::Vector4i (std::max (0, box[0] - margin), std::max (0, box[1] - margin), std::min (w - 1, box[2] + margin),
                          std::min (h - 1, box[3] + margin));
}

OccupancyVolume
majorityVoteOccupancy (const TrackedSequence &seq, const MaskToPointCloud &mapper, double voxel, double margin_mm)
{
  const int w = seq.width, h = seq.height;
  std::vector<Eigen::Matrix4d> mats;
  std::vector<std::vector<Eigen::Vector2d>> pixels;
  std::vector<Eigen::Vector4i> regions;
  for (std::size_t i = 0; i < seq.frames.size (); i += std::size_t (std::max (1, mapper.getFrameInterval ())))
  {
    Eigen::Matrix4d m;
    if (!mapper.frameMatrix (seq.frames[i], m))
      continue;
    const auto sel = mapper.selectedPixels (seq.frames[i], w, h);
    std::vector<Eigen::Vector2d> px;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (sel[std::size_t (y) * w + x])
          px.emplace_back (x, y);
    if (px.empty ())
      continue;
    regions.push_back (voteRegion (px, w, h, mapper.getImageToProbe (), margin_mm));
    mats.push_back (m);
    pixels.push_back (std::move (px));
  }
  if (mats.empty ())
    throw std::invalid_argument ("majority-vote occupancy: no frame has a usable transform and a mask pixel");
  return majorityVoteOccupancy (mats, pixels, regions, voxel);
}
} // namespace pcl_neural_sdf
