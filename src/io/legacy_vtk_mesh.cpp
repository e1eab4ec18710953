// Legacy VTK POLYDATA read here, not by VTK: VTK 9.1's vtkPolyDataReader dereferences null when a section holds fewer
// numbers than its header claims or a word where a number belongs (found by fuzzing, test/fuzz/regressions/mesh_vtk).
// Every count is checked against the bytes present before anything is reserved for it.
#include <pcl_neural_sdf/io/file_read.h>
#include <pcl_neural_sdf/io/mesh_io.h>
#include "io/printable.h"

#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
namespace
{
class LegacyVtkParser
{
public:
  LegacyVtkParser (const std::string &path, const std::string &data) : path_ (path), d_ (data) {}

  [[noreturn]] void
  fail (const std::string &what) const
  {
    throw std::runtime_error (path_ + ": " + what);
  }

  std::string
  line ()
  {
    const std::size_t eol = d_.find ('\n', pos_);
    std::string l = d_.substr (pos_, eol == std::string::npos ? std::string::npos : eol - pos_);
    pos_ = eol == std::string::npos ? d_.size () : eol + 1;
    while (!l.empty () && (l.back () == '\r' || l.back () == ' ' || l.back () == '\t'))
      l.pop_back ();
    return l;
  }

  bool
  atEnd ()
  {
    while (pos_ < d_.size () && std::isspace (static_cast<unsigned char> (d_[pos_])))
      ++pos_;
    return pos_ >= d_.size ();
  }

  /** The next word, shown with control bytes as '?' in messages. */
  std::string
  word (const std::string &what)
  {
    if (atEnd ())
      fail ("truncated: " + what + " missing");
    const std::size_t start = pos_;
    while (pos_ < d_.size () && !std::isspace (static_cast<unsigned char> (d_[pos_])))
      ++pos_;
    return d_.substr (start, pos_ - start);
  }

  std::uint64_t
  count (const std::string &what)
  {
    const std::string w = word (what);
    errno = 0;
    char *end = nullptr;
    const unsigned long long v = std::strtoull (w.c_str (), &end, 10);
    if (w.empty () || !std::isdigit (static_cast<unsigned char> (w[0])) || *end != '\0' || errno != 0)
      fail (what + " '" + printable (w) + "' is not a count");
    return v;
  }

  /** Bytes of one binary value of VTK type `type`; 0 when unknown. */
  static int
  typeSize (const std::string &type)
  {
    if (type == "float" || type == "int" || type == "unsigned_int" || type == "vtktypeint32" || type == "vtktypeuint32")
      return 4;
    if (type == "double" || type == "long" || type == "unsigned_long" || type == "vtkIdType" || type == "vtktypeint64" ||
        type == "vtktypeuint64")
      return 8;
    if (type == "short" || type == "unsigned_short")
      return 2;
    if (type == "char" || type == "unsigned_char" || type == "bit")
      return 1;
    return 0;
  }

  /** `n` numbers of `type`, ASCII words or big-endian binary; the count checked against what the file holds first. */
  std::vector<double>
  numbers (std::uint64_t n, const std::string &type, const std::string &what)
  {
    const int size = typeSize (type);
    if (size == 0)
      fail (what + ": data type '" + printable (type) + "' is not supported");
    const std::uint64_t left = d_.size () - std::min<std::size_t> (pos_, d_.size ());
    if (n > left / (binary_ ? std::uint64_t (size) : 2) + (binary_ ? 0 : 1))
      fail ("truncated: " + what + " claims " + std::to_string (n) + " values, more than the file holds");
    std::vector<double> v (n);
    if (!binary_)
    {
      for (auto &x : v)
      {
        const std::string w = word (what);
        char *end = nullptr;
        x = std::strtod (w.c_str (), &end);
        if (*end != '\0')
          fail (what + ": '" + printable (w) + "' is not a number");
      }
      return v;
    }
    line ();  // binary data start on the line after the keyword's
    if (n * std::uint64_t (size) > d_.size () - pos_)
      fail ("truncated: " + what + " claims " + std::to_string (n) + " values, more than the file holds");
    for (auto &x : v)
    {
      unsigned char b[8];
      for (int k = 0; k < size; ++k)
        b[k] = static_cast<unsigned char> (d_[pos_ + std::size_t (size - 1 - k)]);  // big-endian
      pos_ += std::size_t (size);
      x = decode (b, type);
    }
    return v;
  }

  static double
  decode (const unsigned char *b, const std::string &t)
  {
    auto as = [b] (auto v) { std::memcpy (&v, b, sizeof v); return double (v); };
    if (t == "float") return as (float ());
    if (t == "double") return as (double ());
    if (t == "int" || t == "vtktypeint32") return as (std::int32_t ());
    if (t == "unsigned_int" || t == "vtktypeuint32") return as (std::uint32_t ());
    if (t == "short") return as (std::int16_t ());
    if (t == "unsigned_short") return as (std::uint16_t ());
    if (t == "char") return as (std::int8_t ());
    if (t == "unsigned_char" || t == "bit") return as (std::uint8_t ());
    if (t == "unsigned_long" || t == "vtktypeuint64") return as (std::uint64_t ());
    return as (std::int64_t ());
  }

  /** A cell section (VERTICES, LINES, POLYGONS, TRIANGLE_STRIPS), legacy ("n size", then per cell its size and its
    * indices) or 5.x ("OFFSETS type" n + 1 offsets, "CONNECTIVITY type" size indices); indices checked against the
    * points. */
  std::vector<std::vector<std::uint32_t>>
  cells (const std::string &key, std::uint64_t points)
  {
    const std::uint64_t a = count (key + " count"), b = count (key + " size");
    std::vector<double> ids;
    std::vector<std::pair<std::size_t, std::size_t>> spans;  // each cell's [from, to) in ids
    const std::size_t save = pos_;
    if (!atEnd () && word (key) == "OFFSETS")
    {
      const std::vector<double> offsets = numbers (a, word (key + " OFFSETS type"), key + " OFFSETS");
      if (word (key + " CONNECTIVITY") != "CONNECTIVITY")
        fail (key + ": CONNECTIVITY missing after OFFSETS");
      ids = numbers (b, word (key + " CONNECTIVITY type"), key + " CONNECTIVITY");
      for (std::size_t c = 0; c < offsets.size (); ++c)
        if (!(offsets[c] >= (c ? offsets[c - 1] : 0.0)) || offsets[c] > double (b))
          fail (key + ": OFFSETS are not increasing within the CONNECTIVITY");
      if (!offsets.empty () && (offsets.front () != 0 || offsets.back () != double (b)))
        fail (key + ": OFFSETS do not span the CONNECTIVITY");
      for (std::size_t c = 0; c + 1 < offsets.size (); ++c)
        spans.emplace_back (std::size_t (offsets[c]), std::size_t (offsets[c + 1]));
    }
    else
    {
      pos_ = save;
      ids = numbers (b, "int", key);
      std::uint64_t at = 0;
      for (std::uint64_t c = 0; c < a; ++c)
      {
        if (at >= b || !(ids[at] >= 0) || double (b - at - 1) < ids[at])
          fail (key + ": cell " + std::to_string (c) + " of " + std::to_string (a) + " does not fit in the " +
                std::to_string (b) + " values given");
        spans.emplace_back (std::size_t (at + 1), std::size_t (at + 1 + std::uint64_t (ids[at])));
        at = spans.back ().second;
      }
      if (at != b)
        fail (key + ": " + std::to_string (a) + " cells use " + std::to_string (at) + " of the " + std::to_string (b) +
              " values given");
    }
    std::vector<std::vector<std::uint32_t>> out;
    out.reserve (spans.size ());
    for (std::size_t c = 0; c < spans.size (); ++c)
    {
      std::vector<std::uint32_t> cell;
      for (std::size_t k = spans[c].first; k < spans[c].second; ++k)
      {
        if (!(ids[k] >= 0 && ids[k] < double (points)) || ids[k] != std::floor (ids[k]))
          fail (key + ": cell " + std::to_string (c) + " refers to point " + std::to_string (ids[k]) + ", but there are " +
                std::to_string (points) + " points");
        cell.push_back (std::uint32_t (ids[k]));
      }
      out.push_back (std::move (cell));
    }
    return out;
  }

  pcl::PolygonMesh
  parse ()
  {
    if (line ().compare (0, 22, "# vtk DataFile Version") != 0)
      fail ("not a legacy VTK file (no '# vtk DataFile Version' line)");
    line ();  // the title
    const std::string format = line ();
    if (format != "ASCII" && format != "BINARY")
      fail ("legacy VTK format '" + printable (format) + "' is neither ASCII nor BINARY");
    binary_ = format == "BINARY";
    if (word ("DATASET") != "DATASET" || word ("DATASET type") != "POLYDATA")
      fail ("not a VTK POLYDATA file (only polygonal meshes are read)");
    pcl::PointCloud<pcl::PointXYZ> cloud;
    std::vector<std::vector<std::uint32_t>> polys;
    bool have_points = false;
    while (!atEnd ())
    {
      const std::string key = word ("section");
      if (key == "POINT_DATA" || key == "CELL_DATA")
        break;  // attributes: not part of the mesh
      if (key == "METADATA")
      {
        line ();  // the rest of the METADATA line, then up to the blank line that ends the block
        while (pos_ < d_.size () && !line ().empty ())
          ;
        continue;
      }
      if (key == "FIELD")
      {
        word ("FIELD name");
        const std::uint64_t arrays = count ("FIELD arrays");
        for (std::uint64_t k = 0; k < arrays; ++k)
        {
          word ("FIELD array name");
          const std::uint64_t comps = count ("FIELD components"), tuples = count ("FIELD tuples");
          if (tuples && comps > (d_.size () - pos_) / tuples)
            fail ("truncated: a FIELD array claims more values than the file holds");
          numbers (comps * tuples, word ("FIELD type"), "FIELD array");
        }
        continue;
      }
      if (key == "POINTS")
      {
        const std::uint64_t n = count ("POINTS count");
        const std::vector<double> xyz = numbers (3 * n, word ("POINTS type"), "POINTS");
        cloud.resize (std::size_t (n));
        for (std::size_t k = 0; k < n; ++k)
        {
          if (!std::isfinite (xyz[3 * k]) || !std::isfinite (xyz[3 * k + 1]) || !std::isfinite (xyz[3 * k + 2]))
            fail ("point " + std::to_string (k) + " is not finite");
          cloud[k] = pcl::PointXYZ (float (xyz[3 * k]), float (xyz[3 * k + 1]), float (xyz[3 * k + 2]));
        }
        have_points = true;
        continue;
      }
      if (key == "VERTICES" || key == "LINES" || key == "POLYGONS" || key == "TRIANGLE_STRIPS")
      {
        if (!have_points)
          fail (key + " before POINTS");
        auto c = cells (key, cloud.size ());
        if (key == "POLYGONS")
          polys.insert (polys.end (), c.begin (), c.end ());
        continue;
      }
      fail ("unexpected '" + printable (key) + "' in a POLYDATA file");
    }
    if (cloud.empty ())
      fail ("no POINTS (an empty mesh)");
    pcl::PolygonMesh mesh;
    pcl::toPCLPointCloud2 (cloud, mesh.cloud);
    mesh.polygons.resize (polys.size ());
    for (std::size_t k = 0; k < polys.size (); ++k)
      mesh.polygons[k].vertices.assign (polys[k].begin (), polys[k].end ());
    return mesh;
  }

private:
  std::string path_;
  const std::string &d_;
  std::size_t pos_ = 0;
  bool binary_ = false;
};
} // namespace

pcl::PolygonMesh
readLegacyVtkMesh (const std::string &path)
{
  return LegacyVtkParser (path, readWholeFile (path)).parse ();
}
} // namespace pcl_neural_sdf
