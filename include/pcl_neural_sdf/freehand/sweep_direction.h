#pragma once

#include <pcl_neural_sdf/freehand/mask_to_points.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>

#include <Eigen/Core>

#include <cstddef>

namespace pcl_neural_sdf
{
/** The direction in which a sweep's frames follow each other: the frames' common normal. */
struct SweepDirection
{
  Eigen::Vector3d direction = Eigen::Vector3d::Zero ();  ///< unit, in the mapper's output frame; zero when none
  /** How parallel the frames are: the largest eigenvalue of the mean of n·nᵀ over the frames' unit normals n (1 = all
    * parallel; 1/2 for two orthogonal views; 1/3 for normals in every direction). */
  double coherence = 0;
  std::size_t frames = 0;  ///< frames whose image-to-output matrix is usable
};

/** The principal axis of the image normals (M·[0 0 1]ᵀ, M = MaskToPointCloud::frameMatrix) of the frames Eq. 1 uses.
  * Tracking jitter moves whole frames, so its ripple on the surface varies from frame to frame, along this direction,
  * and not within a frame: the grid learner's warm start can smooth along it more than across
  * (SdfOptions::grid_sweep_blur). `direction` stays zero when fewer than 2 frames are usable or the coherence is
  * below `min_coherence` (several views, a fan sweep: no one direction). */
SweepDirection sweepDirection (const TrackedSequence &sequence, const MaskToPointCloud &mapper,
                               double min_coherence = 0.9);
} // namespace pcl_neural_sdf
