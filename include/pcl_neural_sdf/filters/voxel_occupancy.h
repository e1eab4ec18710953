#pragma once

#include <pcl/filters/filter.h>
#include <pcl/point_cloud.h>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** A dense voxel occupancy volume: counts of input points per voxel. Voxel (i,j,k) spans
  * grid_origin + [i, i+1)·spacing (same for j, k); its centre is `centre(i,j,k)`. Counts are stored x fastest. */
struct OccupancyVolume
{
  /** The most voxels a volume may have (1 GiB of counts): a scan spans at most a few hundred mm, so a grid beyond this
    * comes from a wrong unit or transform, and is refused before it is allocated. At 0.5 mm it is a 320 mm cube. */
  static constexpr double kMaxVoxels = 268435456.0;  // 2^28

  Eigen::Vector3i dims = Eigen::Vector3i::Zero ();
  Eigen::Vector3i first_index = Eigen::Vector3i::Zero ();  ///< global grid index of voxel (0,0,0)
  Eigen::Vector3d grid_origin = Eigen::Vector3d::Zero ();  ///< the fixed origin of the global grid
  double spacing = 1.0;
  std::vector<std::uint32_t> counts;

  std::size_t index (int i, int j, int k) const { return std::size_t (i) + std::size_t (dims.x ()) * (j + std::size_t (dims.y ()) * k); }
  std::uint32_t count (int i, int j, int k) const
  {
    if (i < 0 || j < 0 || k < 0 || i >= dims.x () || j >= dims.y () || k >= dims.z ())
      return 0;
    return counts[index (i, j, k)];
  }
  Eigen::Vector3d centre (int i, int j, int k) const
  {
    return grid_origin + (Eigen::Vector3d (i, j, k) + first_index.cast<double> () + Eigen::Vector3d::Constant (0.5)) * spacing;
  }
  /** Empties the occupied voxels (count >= min_count) of 26-connected components with fewer than `min_voxels`
    * voxels — speckle, i.e. false-positive blobs of the segmentation; returns how many voxels it emptied. */
  std::size_t removeSmallComponents (std::uint32_t min_count, std::size_t min_voxels);

  /** Occupied (count >= min_count) with at least one of its 6 neighbours empty. */
  bool isBoundary (int i, int j, int k, std::uint32_t min_count) const;

  /** The centres of the occupied voxels (count >= min_count; only boundary ones with `boundary_only`), x fastest. */
  std::vector<Eigen::Vector3d> occupiedCentres (std::uint32_t min_count, bool boundary_only) const;
  /** The centres of the occupied voxels within `depth` voxels of an empty one's centre (Euclidean, exact), x fastest:
    * a solid's outer layers, all a flood fill from outside and a band of that depth around the surface see (the grid
    * learner's warm start and targets), a number that grows with the surface. depth < 1 gives every occupied voxel. */
  std::vector<Eigen::Vector3d> occupiedShell (std::uint32_t min_count, int depth) const;
  /** The same as a flag per voxel (1 = in the shell), in counts' order. */
  std::vector<unsigned char> occupiedShellMask (std::uint32_t min_count, int depth) const;

  /** Builds the volume of `points` (x y z rows) on the grid of the given spacing and origin, with a one-voxel empty
    * margin. Throws std::invalid_argument on spacing <= 0, no points or non-finite coordinates. */
  static OccupancyVolume fromPoints (const std::vector<Eigen::Vector3f> &points, double spacing,
                                     const Eigen::Vector3d &grid_origin = Eigen::Vector3d::Zero ());

  /** VTK XML image (.vti) or MetaImage (.mha) through writeCountVolume (io/volume_io.h): counts as unsigned int,
    * origin at the first voxel's centre, in mm. Atomic. Throws std::runtime_error naming the file. */
  void write (const std::string &path) const;
};
} // namespace pcl_neural_sdf

namespace pcl
{
/** \brief Voxel-grid discretisation of a (freehand ultrasound) point cloud into the paper's volumetric point cloud:
  * one point per occupied voxel, at the voxel centre, on a grid with a fixed origin (so sweeps of one scene share a
  * grid). Voxels with fewer than `minimum count` points are dropped (speckle). With setBoundaryOnly(true) only
  * occupied voxels with an empty 6-neighbour are kept: the surface point cloud (SPC). The occupancy counts stay
  * available (getOccupancy()) for export and for the ISO-surface baseline. */
template <typename PointT>
class VoxelGridOccupancy : public Filter<PointT>
{
public:
  using PointCloud = typename Filter<PointT>::PointCloud;
  using Filter<PointT>::input_;
  using Filter<PointT>::indices_;

  VoxelGridOccupancy () { this->filter_name_ = "VoxelGridOccupancy"; }

  void setLeafSize (double s) { leaf_ = s; }
  double getLeafSize () const { return leaf_; }
  void setGridOrigin (const Eigen::Vector3d &o) { origin_ = o; }
  const Eigen::Vector3d &getGridOrigin () const { return origin_; }
  void setMinimumCount (std::uint32_t n) { min_count_ = n < 1 ? 1 : n; }
  std::uint32_t getMinimumCount () const { return min_count_; }
  /** Occupied 26-connected components with fewer voxels than this are dropped (speckle); 0 or 1 keeps all. */
  void setMinimumComponentSize (std::size_t n) { min_component_ = n; }
  std::size_t getMinimumComponentSize () const { return min_component_; }
  void setBoundaryOnly (bool b) { boundary_only_ = b; }
  bool getBoundaryOnly () const { return boundary_only_; }
  /** The counts of the last filter() call. */
  const pcl_neural_sdf::OccupancyVolume &getOccupancy () const { return volume_; }

protected:
  void applyFilter (PointCloud &output) override;

private:
  double leaf_ = 0.5;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero ();
  std::uint32_t min_count_ = 1;
  std::size_t min_component_ = 0;
  bool boundary_only_ = false;
  pcl_neural_sdf::OccupancyVolume volume_;
};
} // namespace pcl

#include <pcl_neural_sdf/filters/impl/voxel_occupancy.hpp>
