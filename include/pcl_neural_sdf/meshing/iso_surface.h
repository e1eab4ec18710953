#pragma once

#include <pcl_neural_sdf/filters/voxel_occupancy.h>

#include <pcl/PolygonMesh.h>

namespace pcl_neural_sdf
{
/** The ISO-surface baseline of the paper: the voxel occupancy (1 where count >= minimum count) → optional hole
  * filling (morphological closing, a cube of (2r+1)³ voxels) → optional Gaussian smoothing → VTK marching cubes at
  * the iso-level → a welded, closed, outward-oriented mesh in the volume's frame (mm). */
class OccupancyIsoSurface
{
public:
  void setHoleFillingRadius (int voxels) { closing_radius_ = voxels < 0 ? 0 : voxels; }
  int getHoleFillingRadius () const { return closing_radius_; }
  void setGaussianSigma (double voxels) { sigma_ = voxels < 0 ? 0 : voxels; }
  double getGaussianSigma () const { return sigma_; }
  void setMinimumCount (std::uint32_t n) { min_count_ = n < 1 ? 1 : n; }
  std::uint32_t getMinimumCount () const { return min_count_; }
  void setIsoLevel (double iso) { iso_ = iso; }
  double getIsoLevel () const { return iso_; }

  /** Throws std::invalid_argument on an empty volume. */
  void reconstruct (const OccupancyVolume &volume, pcl::PolygonMesh &mesh) const;

private:
  int closing_radius_ = 1;
  double sigma_ = 1.0;
  std::uint32_t min_count_ = 1;
  double iso_ = 0.5;
};
} // namespace pcl_neural_sdf
