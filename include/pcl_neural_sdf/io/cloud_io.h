// Point clouds from and to files.
#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <string>

namespace pcl_neural_sdf
{
/** .pcd, .ply or .xyz/.txt (x y z per line, separated by spaces, tabs or commas; '#' comments) → points in the file's
  * units and frame. A PCD header is checked against the file's size before PCL allocates for it. Throws
  * std::runtime_error "<path>: <problem>" on a missing, unsupported, malformed or empty file. Non-finite points are
  * kept (the learner reports them). */
pcl::PointCloud<pcl::PointXYZ>::Ptr loadPointCloud (const std::string &path);

/** loadPointCloud with the file's normals where it has them — PCD normal_x/normal_y/normal_z, PLY vertex nx/ny/nz,
  * a .xyz whose first point's line holds six numbers (x y z nx ny nz; then every line must) — else zero normals;
  * `has_normals` says which. */
pcl::PointCloud<pcl::PointNormal>::Ptr loadPointCloudWithNormals (const std::string &path, bool &has_normals);

/** Binary PCD, written atomically (writeAtomically). Throws std::runtime_error naming the file. */
void savePointCloud (const std::string &path, const pcl::PointCloud<pcl::PointXYZ> &cloud);
} // namespace pcl_neural_sdf
