#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/cloud_io.h>
#include <pcl_neural_sdf/io/ply_file.h>
#include <pcl_neural_sdf/io/file_read.h>
#include "io/printable.h"
#include "io/pcd_file.h"

#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <map>
#include <numeric>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace pcl_neural_sdf
{

namespace
{
/** Up to `max` numbers from the start of `c` (strtof: "nan" and "inf" are read, reported as non-finite points later);
  * returns how many. */
int
leadingNumbers (const char *c, float *v, int max)
{
  int n = 0;
  for (; n < max; ++n)
  {
    char *end = nullptr;
    v[n] = std::strtof (c, &end);
    if (end == c)
      break;
    c = end;
  }
  return n;
}

/** x y z per line (spaces, tabs or commas; '#' comments), and, `with_normals`, nx ny nz where the first point's line
  * has six numbers (then every line must). */
bool
readXyzFile (const std::string &path, pcl::PointCloud<pcl::PointNormal> &cloud, bool with_normals)
{
  std::ifstream f (path);
  std::string line;
  std::size_t lineno = 0;
  int width = 0;  // 3 or 6, from the first point's line
  while (std::getline (f, line))
  {
    ++lineno;
    const auto first = line.find_first_not_of (" \t\r");
    if (first == std::string::npos || line[first] == '#')
      continue;
    std::replace (line.begin (), line.end (), ',', ' ');
    float v[6];
    const int n = leadingNumbers (line.c_str (), v, 6);
    if (width == 0)
      width = n >= 6 && with_normals ? 6 : 3;
    if (n < width)
      throw std::runtime_error (path + ": line " + std::to_string (lineno) + " is not '" +
                                (width == 6 ? "x y z nx ny nz" : "x y z") + "'");
    pcl::PointNormal p;
    p.x = v[0], p.y = v[1], p.z = v[2];
    p.normal_x = width == 6 ? v[3] : 0.f, p.normal_y = width == 6 ? v[4] : 0.f, p.normal_z = width == 6 ? v[5] : 0.f;
    cloud.push_back (p);
  }
  return width == 6;
}

pcl::PointCloud<pcl::PointNormal>::Ptr
loadCloud (const std::string &path, bool with_normals, bool &has_normals)
{
  pcl::PointCloud<pcl::PointNormal>::Ptr cloud (new pcl::PointCloud<pcl::PointNormal>);
  regularFileSize (path);  // a missing file or a directory, named as such
  const std::string ext = lowerExtension (path);
  has_normals = false;
  if (ext == ".pcd")
    has_normals = detail::readPcdFile (path, *cloud);
  else if (ext == ".ply")  // our reader: PCL's builds width × height points from an obj_info line
  {
    const PlyData ply = readPlyFile (path);
    has_normals = !ply.normals.empty ();
    for (std::size_t i = 0; i < ply.vertices.size (); ++i)
    {
      pcl::PointNormal p;
      p.x = ply.vertices[i][0], p.y = ply.vertices[i][1], p.z = ply.vertices[i][2];
      p.normal_x = has_normals ? ply.normals[i][0] : 0.f;
      p.normal_y = has_normals ? ply.normals[i][1] : 0.f;
      p.normal_z = has_normals ? ply.normals[i][2] : 0.f;
      cloud->push_back (p);
    }
  }
  else if (ext == ".xyz" || ext == ".txt")
    has_normals = readXyzFile (path, *cloud, with_normals);
  else
    throw std::runtime_error (path + ": unsupported point cloud format '" + ext + "' (use .pcd, .ply or .xyz)");
  if (cloud->empty ())
    throw std::runtime_error (path + ": the point cloud is empty");
  return cloud;
}
} // namespace

pcl::PointCloud<pcl::PointNormal>::Ptr
loadPointCloudWithNormals (const std::string &path, bool &has_normals)
{
  return loadCloud (path, true, has_normals);
}

pcl::PointCloud<pcl::PointXYZ>::Ptr
loadPointCloud (const std::string &path)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  regularFileSize (path);
  if (lowerExtension (path) == ".pcd")  // PCL's own conversion, without a normals copy
  {
    detail::readPcdFile (path, *cloud);
    if (cloud->empty ())
      throw std::runtime_error (path + ": the point cloud is empty");
    return cloud;
  }
  bool has_normals = false;
  const auto full = loadCloud (path, false, has_normals);
  cloud->resize (full->size ());
  for (std::size_t i = 0; i < full->size (); ++i)
    (*cloud)[i] = pcl::PointXYZ ((*full)[i].x, (*full)[i].y, (*full)[i].z);
  return cloud;
}

void
savePointCloud (const std::string &path, const pcl::PointCloud<pcl::PointXYZ> &cloud)
{
  writeAtomically (path, [&] (const std::string &tmp) { return pcl::io::savePCDFileBinary (tmp, cloud) >= 0; });
}
} // namespace pcl_neural_sdf
