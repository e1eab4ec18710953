#include "io/pcd_file.h"
#include "io/printable.h"
#include "mesh/vtk_messages.h"

#include <pcl_neural_sdf/io/file_read.h>

#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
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

using PcdHeader = std::map<std::string, std::vector<std::string>>;

[[noreturn]] void
failPcd (const std::string &path, const std::string &what)
{
  throw std::runtime_error (path + ": " + what);
}

/** The header's lines up to DATA, each key once and known, printable. Leaves `f` at the data. */
PcdHeader
readPcdHeader (std::ifstream &f, const std::string &path)
{
  static const std::vector<std::string> keys{"VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH",
                                             "HEIGHT",  "VIEWPOINT", "POINTS", "DATA"};
  PcdHeader header;
  std::string line;
  for (int n = 0; n < 64 && std::getline (f, line); ++n)
  {
    if (line.empty () || line[0] == '#')
      continue;
    for (char c : line)
      if ((static_cast<unsigned char> (c) < 0x20 && c != '\t' && c != '\r') || static_cast<unsigned char> (c) > 0x7e)
        failPcd (path, "not a PCD file (control byte in header line " + std::to_string (n + 1) + ")");
    std::istringstream ls (line);
    std::string key, word;
    ls >> key;
    if (std::find (keys.begin (), keys.end (), key) == keys.end ())
      failPcd (path, "not a PCD file (unexpected header line " + std::to_string (n + 1) + ")");
    if (header.count (key))
      failPcd (path, "PCD header line " + key + " given twice");
    auto &words = header[key];
    while (ls >> word)
      words.push_back (word);
    if (key == "DATA")
      return header;
  }
  failPcd (path, "not a PCD file (no DATA line in the header)");
}

/** What the header says the data holds. */
struct PcdLayout
{
  std::vector<double> per;  ///< COUNT of each field
  double n_points = 0;
  double point_bytes = 0;
};

/** The header's fields (x y z among them, each named once; SIZE, TYPE and COUNT of each in range) and its point
  * count (WIDTH × HEIGHT, as POINTS, not 0). */
PcdLayout
checkPcdFields (PcdHeader &header, const std::string &path)
{
  auto counts = [&] (const std::string &key) {
    std::vector<double> v;
    for (const auto &word : header[key])
    {
      char *end = nullptr;
      const double x = std::strtod (word.c_str (), &end);
      if (*end != '\0' || !(x >= 0) || !(x < 1e15) || x != std::floor (x))
        failPcd (path, "PCD header " + key + " holds '" + printable (word) + "', not a count");
      v.push_back (x);
    }
    return v;
  };
  const auto &fields = header["FIELDS"];
  if (std::set<std::string> (fields.begin (), fields.end ()).size () != fields.size ())
    failPcd (path, "a PCD field is named twice");
  const bool xyz = std::count (fields.begin (), fields.end (), "x") && std::count (fields.begin (), fields.end (), "y") &&
                   std::count (fields.begin (), fields.end (), "z");
  if (!xyz)
    failPcd (path, "the PCD file has no x y z fields");
  const std::vector<double> sizes = counts ("SIZE"), width = counts ("WIDTH"), height = counts ("HEIGHT"),
                            points = counts ("POINTS");
  PcdLayout layout;
  layout.per = counts ("COUNT");
  std::vector<double> &per = layout.per;
  if (per.empty ())
    per.assign (fields.size (), 1);
  if (sizes.size () != fields.size () || header["TYPE"].size () != fields.size () || per.size () != fields.size ())
    failPcd (path, "PCD header FIELDS, SIZE, TYPE and COUNT differ in length");
  for (std::size_t k = 0; k < sizes.size (); ++k)
    if ((sizes[k] != 1 && sizes[k] != 2 && sizes[k] != 4 && sizes[k] != 8) || per[k] < 1 || per[k] > 1e6 ||
        header["TYPE"][k].size () != 1 || std::string ("FIU").find (header["TYPE"][k][0]) == std::string::npos)
      failPcd (path, "PCD field " + printable (fields[k]) + ": size, type or count out of range");
  if (width.size () != 1 || height.size () != 1 || (points.size () != 1 ? false : points[0] != width[0] * height[0]))
    failPcd (path, "PCD header WIDTH x HEIGHT (and POINTS) disagree");
  layout.n_points = width[0] * height[0];
  if (layout.n_points == 0)  // PCL's conversion of an empty cloud takes &cloud[0] of an empty vector
    failPcd (path, "the point cloud is empty (WIDTH x HEIGHT = 0)");
  for (std::size_t k = 0; k < sizes.size (); ++k)
    layout.point_bytes += sizes[k] * per[k];
  return layout;
}

/** ASCII data: a point a line (blank lines skipped, as PCL does), each of COUNT's values, numbers only: PCL's reader
  * keeps the header's WIDTH whatever the lines hold, and its conversion then reads past the data. */
void
checkPcdAsciiData (std::ifstream &f, const PcdLayout &layout, const std::string &path)
{
  const double values = std::accumulate (layout.per.begin (), layout.per.end (), 0.0);
  const double n_points = layout.n_points;
  double lines = 0;
  for (std::string data; std::getline (f, data);)
  {
    std::istringstream ds (data);
    double tokens = 0;
    for (std::string tok; ds >> tok; ++tokens)
    {
      char *end = nullptr;
      std::strtod (tok.c_str (), &end);
      if (*end != '\0')
        failPcd (path, "PCD data line " + shortNumber (lines + 1) + ": '" + printable (tok) + "' is not a number");
    }
    if (tokens == 0)
      continue;
    if (tokens != values)
      failPcd (path, "PCD data line " + shortNumber (lines + 1) + " holds " + shortNumber (tokens) + " values, not " +
                         shortNumber (values));
    if (++lines > n_points)
      break;
  }
  if (lines != n_points)
    failPcd (path, "the PCD header claims " + shortNumber (n_points) + " points, the data holds " +
                       (lines > n_points ? "more" : shortNumber (lines)));
}

/** Binary data: the points fit the file; binary_compressed: two uint32 sizes, then LZF data — compressed within the
  * file, uncompressed what the points need (LZF expands at most ~100:1). */
void
checkPcdBinaryData (std::ifstream &f, bool compressed, const PcdLayout &layout, const std::string &path)
{
  const std::streamoff here = f.tellg ();
  f.seekg (0, std::ios::end);
  const double remaining = double (f.tellg () - here);
  f.seekg (here);
  if (!compressed)
  {
    if (layout.n_points * layout.point_bytes > remaining)
      failPcd (path, "the PCD header claims " + shortNumber (layout.n_points) + " points, more than the file holds");
    return;
  }
  std::uint32_t sz[2] = {0, 0};
  f.read (reinterpret_cast<char *> (sz), sizeof sz);
  if (!f || sz[0] > remaining - 8 || double (sz[1]) != layout.n_points * layout.point_bytes ||
      double (sz[1]) > 100.0 * sz[0] + 1024)
    failPcd (path, "the PCD binary_compressed sizes do not fit the header or the file");
}
} // namespace

void
checkPcdFile (const std::string &path)
{
  std::ifstream f (path, std::ios::binary);
  PcdHeader header = readPcdHeader (f, path);
  const PcdLayout layout = checkPcdFields (header, path);
  const auto &words = header["DATA"];
  const std::string kind = words.empty () ? "" : words[0];
  if (kind == "ascii")
    checkPcdAsciiData (f, layout, path);
  else if (kind == "binary" || kind == "binary_compressed")
    checkPcdBinaryData (f, kind == "binary_compressed", layout, path);
  else
    failPcd (path, "PCD DATA '" + printable (kind) + "' is not ascii, binary or binary_compressed");
}

void
readPcdFile (const std::string &path, pcl::PointCloud<pcl::PointXYZ> &cloud)
{
  checkPcdFile (path);
  QuietReaders quiet;
  if (pcl::io::loadPCDFile (path, cloud) < 0)
    throw std::runtime_error (path + ": cannot parse as pcd (corrupt or not a point cloud)");
}

bool
readPcdFile (const std::string &path, pcl::PointCloud<pcl::PointNormal> &cloud)
{
  checkPcdFile (path);
  QuietReaders quiet;
  pcl::PCLPointCloud2 blob;
  if (pcl::io::loadPCDFile (path, blob) < 0)
    throw std::runtime_error (path + ": cannot parse as pcd (corrupt or not a point cloud)");
  int normal_fields = 0;
  for (const auto &f : blob.fields)
    normal_fields += f.name == "normal_x" || f.name == "normal_y" || f.name == "normal_z";
  pcl::fromPCLPointCloud2 (blob, cloud);  // fields the file lacks stay 0
  return normal_fields == 3;
}
} // namespace detail
} // namespace pcl_neural_sdf
