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

pcl::PointCloud<pcl::PointXYZ>::Ptr
loadPointCloud (const std::string &path)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  regularFileSize (path);  // a missing file or a directory, named as such
  const std::string ext = lowerExtension (path);
  if (ext == ".pcd")
    detail::readPcdFile (path, *cloud);
  else if (ext == ".ply")  // our reader: PCL's builds width × height points from an obj_info line
    for (const auto &v : readPlyFile (path).vertices)
      cloud->push_back (pcl::PointXYZ (v[0], v[1], v[2]));
  else if (ext == ".xyz" || ext == ".txt")
  {
    std::ifstream f (path);
    std::string line;
    std::size_t lineno = 0;
    while (std::getline (f, line))
    {
      ++lineno;
      const auto first = line.find_first_not_of (" \t\r");
      if (first == std::string::npos || line[first] == '#')
        continue;
      std::replace (line.begin (), line.end (), ',', ' ');
      // strtof, unlike operator>>, reads "nan" and "inf": those are reported as non-finite points later.
      float v[3];
      const char *c = line.c_str ();
      for (float &x : v)
      {
        char *end = nullptr;
        x = std::strtof (c, &end);
        if (end == c)
          throw std::runtime_error (path + ": line " + std::to_string (lineno) + " is not 'x y z'");
        c = end;
      }
      cloud->push_back (pcl::PointXYZ (v[0], v[1], v[2]));
    }
  }
  else
    throw std::runtime_error (path + ": unsupported point cloud format '" + ext + "' (use .pcd, .ply or .xyz)");
  if (cloud->empty ())
    throw std::runtime_error (path + ": the point cloud is empty");
  return cloud;
}

void
savePointCloud (const std::string &path, const pcl::PointCloud<pcl::PointXYZ> &cloud)
{
  writeAtomically (path, [&] (const std::string &tmp) { return pcl::io::savePCDFileBinary (tmp, cloud) >= 0; });
}
} // namespace pcl_neural_sdf
