// Internal: PCD point clouds, checked before PCL's reader sees them.
#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <string>

namespace pcl_neural_sdf
{
namespace detail
{
/** PCL's PCD reader crashes on some garbage (fuzzing: a DATA line of another kind, fields without sizes, a header
  * key given twice): the header must be PCL's own shape — each key once, FIELDS / SIZE / TYPE / COUNT of one length,
  * POINTS = WIDTH x HEIGHT, DATA ascii | binary | binary_compressed — and the points it claims must fit in the bytes
  * that follow, before PCL allocates for them. Throws std::runtime_error "<path>: <problem>". */
void checkPcdFile (const std::string &path);
/** checkPcdFile, then PCL's reader (its messages suppressed); x y z of every point. */
void readPcdFile (const std::string &path, pcl::PointCloud<pcl::PointXYZ> &cloud);
/** The same with normal_x, normal_y, normal_z where the file has all three (returns whether it had); zero otherwise. */
bool readPcdFile (const std::string &path, pcl::PointCloud<pcl::PointNormal> &cloud);
} // namespace detail
} // namespace pcl_neural_sdf
