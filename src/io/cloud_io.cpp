#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/cloud_io.h>
#include <pcl_neural_sdf/io/mesh_file_check.h>
#include <pcl_neural_sdf/io/vtk_messages.h>

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <algorithm>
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
std::string
shortNumber (double v)
{
  std::ostringstream o;
  o << v;
  return o.str ();
}

/** PCL's PCD reader crashes on some garbage; check the header's shape before handing the file to it. */
void
checkPcdHeader (const std::string &path)
{
  static const std::vector<std::string> keys{"VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH",
                                             "HEIGHT",  "VIEWPOINT", "POINTS", "DATA"};
  std::ifstream f (path, std::ios::binary);
  std::string line;
  bool has_xyz = false;
  double points = 0, point_bytes = 0;
  std::vector<double> sizes, counts;
  for (int n = 0; n < 32 && std::getline (f, line); ++n)
  {
    if (line.empty () || line[0] == '#')
      continue;
    std::istringstream ls (line);
    std::string key;
    ls >> key;
    if (std::find (keys.begin (), keys.end (), key) == keys.end ())
      throw std::runtime_error (path + ": not a PCD file (unexpected header line " + std::to_string (n + 1) + ")");
    if (key == "FIELDS")
    {
      std::set<std::string> fields{std::istream_iterator<std::string> (ls), std::istream_iterator<std::string> ()};
      has_xyz = fields.count ("x") && fields.count ("y") && fields.count ("z");
    }
    if (key == "SIZE" || key == "COUNT" || key == "POINTS")
    {
      std::vector<double> v;
      std::string word;
      while (ls >> word)
      {
        char *end = nullptr;
        const double x = std::strtod (word.c_str (), &end);
        if (*end != '\0' || !(x >= 0) || !std::isfinite (x))
          throw std::runtime_error (path + ": PCD header " + key + " holds '" + word + "', not a count");
        v.push_back (x);
      }
      (key == "SIZE" ? sizes : key == "COUNT" ? counts : v) = v;
      if (key == "POINTS" && !v.empty ())
        points = v[0];
    }
    if (key == "DATA")
    {
      if (!has_xyz)
        throw std::runtime_error (path + ": the PCD file has no x y z fields");
      // The points the header claims must fit in the bytes that follow (binary: their size; ascii: at least two
      // characters a point), before PCL allocates for them.
      for (std::size_t i = 0; i < sizes.size (); ++i)
        point_bytes += sizes[i] * (i < counts.size () ? counts[i] : 1);
      std::string kind;
      ls >> kind;
      const std::streamoff here = f.tellg ();
      f.seekg (0, std::ios::end);
      const double remaining = double (f.tellg () - here);
      const double needed = kind == "ascii" ? 2 * points : kind == "binary" ? points * point_bytes : 0;
      if (needed > remaining)
        throw std::runtime_error (path + ": the PCD header claims " + shortNumber (points) + " points, more than the file holds");
      return;
    }
  }
  throw std::runtime_error (path + ": not a PCD file (no DATA line in the header)");
}

} // namespace

pcl::PointCloud<pcl::PointXYZ>::Ptr
loadPointCloud (const std::string &path)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  {
    std::ifstream probe (path);
    if (!probe)
      throw std::runtime_error (path + ": cannot open for reading");
  }
  const std::string ext = lowerExtension (path);
  int rc = 0;
  QuietReaders quiet;
  if (ext == ".pcd")
  {
    checkPcdHeader (path);
    rc = pcl::io::loadPCDFile (path, *cloud);
  }
  else if (ext == ".ply")
  {
    checkPlyFile (path);
    rc = pcl::io::loadPLYFile (path, *cloud);
  }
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
  if (rc < 0)
    throw std::runtime_error (path + ": cannot parse as " + ext.substr (1) + " (corrupt or not a point cloud)");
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
