// Internal: a sweep's frames as the self-consistency fits use them (the self-calibration and the pose refinement):
// each frame's poses, selected pixels, voting region and mask-boundary pixels.
#pragma once

#include <pcl_neural_sdf/freehand/mask_to_points.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
/** One mask-boundary pixel and the index of its frame in SweepPixels. */
struct BoundaryPoint
{
  Eigen::Vector2d pixel;
  std::size_t frame;
};

/** The usable frames of a sweep (every frame_interval-th with valid transforms), in order. */
struct SweepPixels
{
  std::vector<std::size_t> sequence_index;      ///< the frame's index in the sequence
  std::vector<Eigen::Matrix4d> poses;           ///< probe → output frame (the poses alone; pose_only)
  std::vector<Eigen::Matrix4d> image_to_output; ///< with the mapper's calibration (what Eq. 1 uses)
  std::vector<double> times;
  std::vector<std::vector<Eigen::Vector2d>> pixels;
  std::vector<Eigen::Vector4i> regions;  ///< per frame: (x0, y0, x1, y1)
  /** Selected pixels with an unselected 4-neighbour inside the image (the image border is not the object's). */
  std::vector<BoundaryPoint> boundary;
  std::size_t mask_points = 0;
};

/** The sweep's frames through `mapper`; each region is the mask's bounding box grown by `margin_mm`. With
  * `pose_only`, a frame that carries an ImageToReference (its calibration not separable from its pose) is refused
  * (std::invalid_argument naming the frame); else such frames are used through it. Without `keep_pixels`, `pixels`
  * and `regions` stay empty (16 bytes a mask pixel: a caller that votes from MaskToPointCloud::runs needs neither). */
SweepPixels sweepPixels (const TrackedSequence &sequence, const MaskToPointCloud &mapper, double margin_mm, bool pose_only,
                         bool keep_pixels = true);

/** The self-consistency measure J of the fits: the mean distance of the mapped boundary points `x` to their closest
  * surface points `q`, each capped at `cap` (a truncated loss: moving points out of reach cannot lower it); `inliers`:
  * how many are within it. 0 for no point. */
double cappedMeanDistance (const Eigen::MatrixX3d &x, const Eigen::MatrixX3d &q, double cap, std::size_t &inliers);

/** A seeded random subset of at most `n` points, kept in frame order. */
void keepSeededSubset (std::vector<BoundaryPoint> &points, std::size_t n, std::uint64_t seed);
} // namespace detail
} // namespace pcl_neural_sdf
