#pragma once

#include <pcl_neural_sdf/mesh/triangle_mesh.h>

#include <pcl_neural_sdf/freehand/mask_to_points.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>

#include <pcl/PolygonMesh.h>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace pcl_neural_sdf
{
/** Rasterises the cross-section of a closed mesh with an image plane: the mesh is cut by the plane (triangle-plane
  * intersection segments, in pixel coordinates), and the contour is filled scanline by scanline (even-odd rule) at
  * pixel centres. `image_to_mesh` maps [x, y, 0, 1] (pixels) into the mesh's frame (Eq. 1: ProbeToTracker·ImageToProbe). */
std::vector<std::uint8_t> rasteriseCrossSection (const pcl::PolygonMesh &mesh, const Eigen::Matrix4d &image_to_mesh,
                                                 int width, int height);
std::vector<std::uint8_t> rasteriseCrossSection (const TriangleMesh &mesh, const Eigen::Matrix4d &image_to_mesh,
                                                 int width, int height);

struct FrameOverlap
{
  std::size_t frame = 0;
  std::size_t intersection = 0, mesh_pixels = 0, mask_pixels = 0;
  double iou = 0, dice = 0;  ///< 1 when both are empty
};

struct ContourOverlapReport
{
  std::vector<FrameOverlap> frames;        ///< frames with a usable pose
  double iou = 0, dice = 0;                ///< over all pixels of all frames
  double mean_iou = 0, mean_dice = 0;      ///< mean of the per-frame values (frames where either is non-empty)
};

/** IoU = |A∩B|/|A∪B|, Dice = 2|A∩B|/(|A|+|B|) of the mesh's cross-section (A) and the frame's mask (B, the pixels
  * `mapper` selects: labels, clip) per frame. Frames without a usable pose are skipped. */
ContourOverlapReport contourOverlap (const pcl::PolygonMesh &mesh, const TrackedSequence &seq, const MaskToPointCloud &mapper);
} // namespace pcl_neural_sdf
