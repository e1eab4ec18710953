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
  const auto &v = volume_;
  for (int k = 0; k < v.dims.z (); ++k)
    for (int j = 0; j < v.dims.y (); ++j)
      for (int i = 0; i < v.dims.x (); ++i)
      {
        if (v.counts[v.index (i, j, k)] < min_count_)
          continue;
        if (boundary_only_ && !v.isBoundary (i, j, k, min_count_))
          continue;
        const Eigen::Vector3d c = v.centre (i, j, k);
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
