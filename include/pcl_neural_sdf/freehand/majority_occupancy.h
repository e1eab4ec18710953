#pragma once

#include <pcl_neural_sdf/filters/voxel_occupancy.h>
#include <pcl_neural_sdf/freehand/mask_to_points.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>

#include <Eigen/Core>

#include <vector>

namespace pcl_neural_sdf
{
/** Majority-vote occupancy of tracked masks: a voxel is inside (count 1) when more than half of the image pixels that
  * fall into it, over every frame whose region passes through it, are mask pixels; else 0. The union of the masks
  * (VoxelGridOccupancy on the Eq. 1 points) is the envelope of the frames and grows by the tracking noise; the
  * majority lies between disagreeing frames. Frame f maps pixel (x, y) to image_to_output[f]·(x, y, 0, 1); its
  * region (x0, y0, x1, y1) are the pixels that vote (those of the mask's neighbourhood: the rest of the image says
  * nothing about this object); `pixels[f]` are its mask pixels. Grid: `voxel` mm, origin 0, a one-voxel margin.
  * Throws std::invalid_argument on a voxel <= 0, mismatched sizes or a grid above 10⁹ voxels. */
OccupancyVolume majorityVoteOccupancy (const std::vector<Eigen::Matrix4d> &image_to_output,
                                       const std::vector<std::vector<Eigen::Vector2d>> &pixels,
                                       const std::vector<Eigen::Vector4i> &regions, double voxel);

/** The pixels of a frame that vote: its mask pixels' bounding box (x0, y0, x1, y1) grown by `margin_mm` at the
  * calibration's finer pixel spacing, clipped to the w × h image; (w, h, -1, -1), empty, without mask pixels. */
Eigen::Vector4i voteRegion (const std::vector<Eigen::Vector2d> &mask_pixels, int w, int h, const Eigen::Matrix4d &image_to_probe,
                            double margin_mm);

/** The same for a sequence, with `mapper`'s calibration, output frame, frame interval and pixel selection; each
  * frame's region is its mask's bounding box grown by `margin_mm`. Frames without usable transforms or mask pixels
  * are left out. Throws std::invalid_argument when no frame has a mask pixel. */
OccupancyVolume majorityVoteOccupancy (const TrackedSequence &sequence, const MaskToPointCloud &mapper, double voxel,
                                       double margin_mm = 3.0);

/** The same from the sequence's selected pixels as runs (MaskToPointCloud::runs), for w × h images calibrated by
  * `image_to_probe` (its pixel spacing sizes the margin): what FreehandReconstruction votes with, the Eq. 1 points
  * never held. */
OccupancyVolume majorityVoteOccupancy (const MaskToPointCloud::SequenceRuns &runs, int width, int height,
                                       const Eigen::Matrix4d &image_to_probe, double voxel, double margin_mm = 3.0);
} // namespace pcl_neural_sdf
