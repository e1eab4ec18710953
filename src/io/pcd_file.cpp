#include "io/pcd_file.h"
#include "io/printable.h"
#include "mesh/vtk_messages.h"

#include <pcl_neural_sdf/io/file_read.h>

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


} // namespace

void
checkPcdFile (const std::string &path)
{
  static const std::vector<std::string> keys{"VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH",
                                             "HEIGHT",  "VIEWPOINT", "POINTS", "DATA"};
  std::ifstream f (path, std::ios::binary);
  std::map<std::string, std::vector<std::string>> header;
  std::string line;
  auto fail = [&] (const std::string &what) { throw std::runtime_error (path + ": " + what); };
  auto counts = [&] (const std::string &key) {
    std::vector<double> v;
    for (const auto &word : header[key])
    {
      char *end = nullptr;
      const double x = std::strtod (word.c_str (), &end);
      if (*end != '\0' || !(x >= 0) || !(x < 1e15) || x != std::floor (x))
        fail ("PCD header " + key + " holds '" + printable (word) + "', not a count");
      v.push_back (x);
    }
    return v;
  };
  for (int n = 0; n < 64 && std::getline (f, line); ++n)
  {
    if (line.empty () || line[0] == '#')
      continue;
    for (char c : line)
      if ((static_cast<unsigned char> (c) < 0x20 && c != '\t' && c != '\r') || static_cast<unsigned char> (c) > 0x7e)
        fail ("not a PCD file (control byte in header line " + std::to_string (n + 1) + ")");
    std::istringstream ls (line);
    std::string key, word;
    ls >> key;
    if (std::find (keys.begin (), keys.end (), key) == keys.end ())
      fail ("not a PCD file (unexpected header line " + std::to_string (n + 1) + ")");
    if (header.count (key))
      fail ("PCD header line " + key + " given twice");
    auto &words = header[key];
    while (ls >> word)
      words.push_back (word);
    if (key != "DATA")
      continue;
    const auto &fields = header["FIELDS"];
    if (std::set<std::string> (fields.begin (), fields.end ()).size () != fields.size ())
      fail ("a PCD field is named twice");
    const bool xyz = std::count (fields.begin (), fields.end (), "x") && std::count (fields.begin (), fields.end (), "y") &&
                     std::count (fields.begin (), fields.end (), "z");
    if (!xyz)
      fail ("the PCD file has no x y z fields");
    const std::vector<double> sizes = counts ("SIZE"), width = counts ("WIDTH"), height = counts ("HEIGHT"),
                              points = counts ("POINTS");
    std::vector<double> per = counts ("COUNT");
    if (per.empty ())
      per.assign (fields.size (), 1);
    if (sizes.size () != fields.size () || header["TYPE"].size () != fields.size () || per.size () != fields.size ())
      fail ("PCD header FIELDS, SIZE, TYPE and COUNT differ in length");
    for (std::size_t k = 0; k < sizes.size (); ++k)
      if ((sizes[k] != 1 && sizes[k] != 2 && sizes[k] != 4 && sizes[k] != 8) || per[k] < 1 || per[k] > 1e6 ||
          header["TYPE"][k].size () != 1 || std::string ("FIU").find (header["TYPE"][k][0]) == std::string::npos)
        fail ("PCD field " + printable (fields[k]) + ": size, type or count out of range");
    if (width.size () != 1 || height.size () != 1 || (points.size () != 1 ? false : points[0] != width[0] * height[0]))
      fail ("PCD header WIDTH x HEIGHT (and POINTS) disagree");
    const double n_points = width[0] * height[0];
    if (n_points == 0)  // PCL's conversion of an empty cloud takes &cloud[0] of an empty vector
      fail ("the point cloud is empty (WIDTH x HEIGHT = 0)");
    double point_bytes = 0;
    for (std::size_t k = 0; k < sizes.size (); ++k)
      point_bytes += sizes[k] * per[k];
    const std::string kind = words.empty () ? "" : words[0];
    const std::streamoff here = f.tellg ();
    f.seekg (0, std::ios::end);
    const double remaining = double (f.tellg () - here);
    double needed = 0;
    if (kind == "ascii")
    {
      // A point a line (blank lines skipped, as PCL does), each of COUNT's values, numbers only: PCL's reader keeps
      // the header's WIDTH whatever the lines hold, and its conversion then reads past the data.
      const double values = std::accumulate (per.begin (), per.end (), 0.0);
      f.clear ();
      f.seekg (here);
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
            fail ("PCD data line " + shortNumber (lines + 1) + ": '" + printable (tok) + "' is not a number");
        }
        if (tokens == 0)
          continue;
        if (tokens != values)
          fail ("PCD data line " + shortNumber (lines + 1) + " holds " + shortNumber (tokens) + " values, not " +
                shortNumber (values));
        if (++lines > n_points)
          break;
      }
      if (lines != n_points)
        fail ("the PCD header claims " + shortNumber (n_points) + " points, the data holds " +
              (lines > n_points ? "more" : shortNumber (lines)));
      return;
    }
    else if (kind == "binary")
      needed = n_points * point_bytes;
    else if (kind == "binary_compressed")
    {
      // Two uint32 sizes, then LZF data: compressed within the file, uncompressed what the points need (LZF expands
      // at most ~100:1).
      std::uint32_t sz[2] = {0, 0};
      f.seekg (here);
      f.read (reinterpret_cast<char *> (sz), sizeof sz);
      if (!f || sz[0] > remaining - 8 || double (sz[1]) != n_points * point_bytes || double (sz[1]) > 100.0 * sz[0] + 1024)
        fail ("the PCD binary_compressed sizes do not fit the header or the file");
      return;
    }
    else
      fail ("PCD DATA '" + printable (kind) + "' is not ascii, binary or binary_compressed");
    if (needed > remaining)
      fail ("the PCD header claims " + shortNumber (n_points) + " points, more than the file holds");
    return;
  }
  fail ("not a PCD file (no DATA line in the header)");
}

void
readPcdFile (const std::string &path, pcl::PointCloud<pcl::PointXYZ> &cloud)
{
  checkPcdFile (path);
  QuietReaders quiet;
  if (pcl::io::loadPCDFile (path, cloud) < 0)
    throw std::runtime_error (path + ": cannot parse as pcd (corrupt or not a point cloud)");
}
} // namespace detail
} // namespace pcl_neural_sdf
