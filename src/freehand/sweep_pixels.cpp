#include "freehand/sweep_pixels.h"

#include <pcl_neural_sdf/freehand/majority_occupancy.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

namespace pcl_neural_sdf
{
namespace detail
{
SweepPixels
sweepPixels (const TrackedSequence &seq, const MaskToPointCloud &mapper, double margin_mm, bool pose_only,
             bool keep_pixels)
{
  MaskToPointCloud without_calibration = mapper;
  without_calibration.setImageToProbe (Eigen::Matrix4d::Identity ());
  SweepPixels s;
  const int w = seq.width, h = seq.height;
  for (std::size_t i = 0; i < seq.frames.size (); i += std::size_t (mapper.getFrameInterval ()))
  {
    const TrackedFrame &f = seq.frames[i];
    const bool image_to_reference = mapper.getCoordinateFrame () == MaskToPointCloud::Frame::Reference &&
                                    f.validTransform ("ImageToReference");
    if (pose_only && image_to_reference)
      throw std::invalid_argument ("self-calibration: frame " + std::to_string (i) +
                                   " has an ImageToReference: the calibration is not separable from its pose");
    Eigen::Matrix4d pose, image_to_output;
    if (!mapper.frameMatrix (f, image_to_output))
      continue;
    if (image_to_reference)
      pose = image_to_output * mapper.getImageToProbe ().inverse ();
    else if (!without_calibration.frameMatrix (f, pose))
      continue;
    const auto sel = mapper.selectedPixels (f, w, h);
    std::vector<Eigen::Vector2d> px;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
      {
        if (!sel[std::size_t (y) * w + x])
          continue;
        ++s.mask_points;
        if (keep_pixels)
          px.emplace_back (x, y);
        const bool edge = (x > 0 && !sel[std::size_t (y) * w + x - 1]) || (x + 1 < w && !sel[std::size_t (y) * w + x + 1]) ||
                          (y > 0 && !sel[std::size_t (y - 1) * w + x]) || (y + 1 < h && !sel[std::size_t (y + 1) * w + x]);
        if (edge)
          s.boundary.push_back ({Eigen::Vector2d (x, y), s.poses.size ()});
      }
    s.sequence_index.push_back (i);
    s.poses.push_back (pose);
    s.image_to_output.push_back (image_to_output);
    s.times.push_back (f.timestamp);
    if (keep_pixels)
    {
      s.regions.push_back (voteRegion (px, w, h, mapper.getImageToProbe (), margin_mm));
      s.pixels.push_back (std::move (px));
    }
  }
  return s;
}

double
cappedMeanDistance (const Eigen::MatrixX3d &x, const Eigen::MatrixX3d &q, double cap, std::size_t &inliers)
{
  double sum = 0;
  inliers = 0;
  for (Eigen::Index i = 0; i < x.rows (); ++i)
  {
    const double d = (x.row (i) - q.row (i)).norm ();
    inliers += d <= cap;
    sum += std::min (d, cap);
  }
  return x.rows () ? sum / double (x.rows ()) : 0.0;
}

void
keepSeededSubset (std::vector<BoundaryPoint> &points, std::size_t n, std::uint64_t seed)
{
  if (points.size () <= n)
    return;
  std::mt19937_64 rng (seed);
  std::vector<std::size_t> idx (points.size ());
  std::iota (idx.begin (), idx.end (), 0);
  std::shuffle (idx.begin (), idx.end (), rng);
  idx.resize (n);
  std::sort (idx.begin (), idx.end ());
  std::vector<BoundaryPoint> kept;
  for (std::size_t i : idx)
    kept.push_back (points[i]);
  points.swap (kept);
}
} // namespace detail
} // namespace pcl_neural_sdf
