#pragma once

#include <pcl_neural_sdf/filters/voxel_occupancy.h>

template <typename PointT> void
pcl::VoxelGridOccupancy<PointT>::applyFilter (PointCloud &output)
{
  std::vector<Eigen::Vector3f> pts;
  pts.reserve (indices_->size ());
  for (const auto i : *indices_)
  {
    const PointT &p = (*input_)[i];
    if (std::isfinite (p.x) && std::isfinite (p.y) && std::isfinite (p.z))
      pts.emplace_back (p.x, p.y, p.z);
  }
  output.clear ();
  if (pts.empty ())
  {
    volume_ = pcl_neural_sdf::OccupancyVolume ();
    return;
  }
  volume_ = pcl_neural_sdf::OccupancyVolume::fromPoints (pts, leaf_, origin_);
  if (min_component_ > 1)
    volume_.removeSmallComponents (min_count_, min_component_);
  for (const auto &c : volume_.occupiedCentres (min_count_, boundary_only_))
  {
    PointT p;
    p.x = float (c.x ());
    p.y = float (c.y ());
    p.z = float (c.z ());
    output.push_back (p);
  }
  output.width = static_cast<std::uint32_t> (output.size ());
  output.height = 1;
  output.is_dense = true;
}
