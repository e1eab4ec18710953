#include <pcl_neural_sdf/io/ply_file.h>
#include <pcl_neural_sdf/io/file_read.h>
#include "io/printable.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
/** A whole non-negative number, or an error naming `what`. */
std::uint64_t
count (const std::string &path, const std::string &word, const std::string &what)
{
  if (word.empty () || !std::isdigit (static_cast<unsigned char> (word[0])))
    failReading (path, what + " '" + word + "' is not a count");
  errno = 0;
  char *end = nullptr;
  const unsigned long long v = std::strtoull (word.c_str (), &end, 10);
  if (*end != '\0' || errno != 0)
    failReading (path, what + " '" + word + "' is not a count");
  return v;
}

int
plyTypeSize (const std::string &t)
{
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8")
    return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16")
    return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32")
    return 4;
  if (t == "double" || t == "float64")
    return 8;
  return 0;
}

struct PlyProperty
{
  bool list = false;
  std::string count_type, type, name;
};

struct PlyElement
{
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

/** An integer of PLY type `t` at `p` (binary, either byte order). */
double
binaryValue (const char *p, const std::string &t, bool big_endian)
{
  const int n = plyTypeSize (t);
  unsigned char b[8];
  std::memcpy (b, p, n);
  if (big_endian)
    for (int i = 0; i < n / 2; ++i)
      std::swap (b[i], b[n - 1 - i]);
  if (t == "char" || t == "int8")
    return double (std::int8_t (b[0]));
  if (t == "uchar" || t == "uint8")
    return double (b[0]);
  std::int16_t s16;
  std::uint16_t u16;
  std::int32_t s32;
  std::uint32_t u32;
  float f32;
  double f64;
  if (t == "short" || t == "int16")
    return std::memcpy (&s16, b, 2), double (s16);
  if (t == "ushort" || t == "uint16")
    return std::memcpy (&u16, b, 2), double (u16);
  if (t == "int" || t == "int32")
    return std::memcpy (&s32, b, 4), double (s32);
  if (t == "uint" || t == "uint32")
    return std::memcpy (&u32, b, 4), double (u32);
  if (t == "float" || t == "float32")
    return std::memcpy (&f32, b, 4), double (f32);
  return std::memcpy (&f64, b, 8), f64;
}
/** A PLY header as declared: its format and its elements with their properties. */
struct PlyHeader
{
  std::string format;
  std::vector<PlyElement> elements;
};

/** The header, checked line by line (what VTK's and PCL's header parsers would misread); `pos` is left at the body. */
PlyHeader
readPlyHeader (const std::string &path, const std::string &data, std::size_t &pos)
{
  auto nextLine = [&] () -> std::string {
    const std::size_t eol = data.find ('\n', pos);
    if (eol == std::string::npos)
      failReading (path, "truncated PLY header (no end_header)");
    std::string line = data.substr (pos, eol - pos);
    pos = eol + 1;
    if (!line.empty () && line.back () == '\r')
      line.pop_back ();
    for (char c : line)  // the readers split a header line at a CR or NUL where this check would not
      if (static_cast<unsigned char> (c) < 0x20 && c != '\t')
        failReading (path, "PLY header line holds a control byte");
    return line;
  };
  if (nextLine () != "ply")
    failReading (path, "not a PLY file (no 'ply' magic line)");
  PlyHeader h;
  std::string &format = h.format;
  std::vector<PlyElement> &elements = h.elements;
  for (int lines = 0;; ++lines)
  {
    if (lines > 10000)
      failReading (path, "PLY header of more than 10000 lines");
    const std::string line = nextLine ();
    std::istringstream ls (line);
    std::string key;
    ls >> key;
    if (key.empty ())  // VTK's header parser reads a line of no words as one and corrupts its state (ply_close freed garbage; fuzzing)
      failReading (path, "PLY header line " + std::to_string (lines + 2) + " is empty");
    if (key == "end_header")
      break;
    if (key == "format")
    {
      if (!format.empty ())
        failReading (path, "PLY format line given twice");
      std::string version;
      ls >> format >> version;
      if (version != "1.0")
        failReading (path, "PLY version '" + printable (version) + "' is not 1.0");
    }
    else if (key == "element")
    {
      PlyElement e;
      std::string n;
      ls >> e.name >> n;
      if (e.name.empty () || !std::isalpha (static_cast<unsigned char> (e.name[0])))
        failReading (path, "PLY element name '" + printable (e.name) + "' is not a name");
      e.count = count (path, n, "PLY element " + printable (e.name) + " count");
      for (const auto &other : elements)
        if (other.name == e.name)
          failReading (path, "PLY element " + printable (e.name) + " declared twice");
      elements.push_back (e);
    }
    else if (key == "property")
    {
      if (elements.empty ())
        failReading (path, "PLY property before any element");
      PlyProperty p;
      std::string t;
      ls >> t;
      if (t == "list")
      {
        p.list = true;
        ls >> p.count_type >> p.type >> p.name;
        if (!plyTypeSize (p.count_type) || p.count_type == "float" || p.count_type == "double")
          failReading (path, "PLY list count type '" + printable (p.count_type) + "' is not an integer type");
      }
      else
        p.type = t, ls >> p.name;
      if (!plyTypeSize (p.type))
        failReading (path, "unknown PLY property type '" + printable (p.type) + "'");
      std::string extra;
      if (p.name.empty () || (ls >> extra))  // VTK reads the name from a word that is not there (strdup of garbage; fuzzing)
        failReading (path, "PLY property line '" + printable (line) + "' needs exactly one name after its type(s)");
      for (const auto &other : elements.back ().properties)
        if (other.name == p.name)
          failReading (path, "PLY property " + printable (p.name) + " declared twice in element " + printable (elements.back ().name));
      elements.back ().properties.push_back (p);
    }
    else if (key != "comment" && key != "obj_info" && !key.empty ())
      failReading (path, "unexpected PLY header line starting '" + printable (line) + "'");
  }
  for (const auto &e : elements)  // VTK's reader frees garbage for an element without properties
    if (e.properties.empty ())
      failReading (path, "PLY element " + printable (e.name) + " has no properties");
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
    failReading (path, "unknown PLY format '" + printable (format) + "'");
  return h;
}

/** The vertex count, once the vertex and face elements are what PCL's and VTK's readers assume. */
std::uint64_t
checkPlyElements (const std::string &path, const std::vector<PlyElement> &elements)
{
  // PCL's and VTK's readers index the x, y, z of a "vertex" element without looking whether there is one.
  const PlyElement *vertex_element = nullptr;
  for (const auto &e : elements)
    if (e.name == "vertex")
      vertex_element = &e;
  int xyz = 0;
  for (const auto &p : vertex_element ? vertex_element->properties : std::vector<PlyProperty> ())
  {
    if (p.list)
      failReading (path, "PLY vertex property " + printable (p.name) +
                        " is a list (PCL's reader asserts on it)");
    xyz += p.name == "x" || p.name == "y" || p.name == "z";
  }
  if (xyz != 3)
    failReading (path, "no PLY 'vertex' element with x, y and z properties");
  const std::uint64_t vertices = vertex_element->count;
  // VTK's reader frees garbage for a face element whose vertex indices are missing or not a list.
  for (const auto &e : elements)
  {
    if (e.name != "face" || e.count == 0)
      continue;
    int lists = 0;
    for (const auto &p : e.properties)
      if (p.name == "vertex_indices" || p.name == "vertex_index")
      {
        if (!p.list)
          failReading (path, "PLY face property " + p.name + " is not a list");
        ++lists;
      }
    if (lists != 1)
      failReading (path, "PLY face element needs one vertex_indices list, has " + std::to_string (lists));
  }
  return vertices;
}

/** The bytes (or words) the header claims must be there, and ASCII data must be text. */
void
checkPlyBodySize (const std::string &path, const std::string &data, std::size_t pos, const PlyHeader &h)
{
  const std::uint64_t size = data.size ();
  const std::vector<PlyElement> &elements = h.elements;
  const bool ascii = h.format == "ascii";
  std::uint64_t minimum = 0;
  for (const auto &e : elements)
  {
    std::uint64_t item = 0;
    for (const auto &p : e.properties)
      item += ascii ? 2 : std::uint64_t (plyTypeSize (p.list ? p.count_type : p.type));
    if (item && e.count > (size - pos) / item)
      failReading (path, "truncated: the header claims " + std::to_string (e.count) + " " + e.name + " elements, more than the file holds");
    minimum += e.count * item;
  }
  if (minimum > size - pos)
    failReading (path, "truncated: the header claims more data than the file holds");
  const char *p = data.data () + pos, *end = data.data () + data.size ();
  // VTK's ASCII tokenizer runs past a NUL or other binary byte (strtol on a dangling word).
  if (ascii)
    for (const char *c = p; c < end; ++c)
    {
      const unsigned char u = static_cast<unsigned char> (*c);
      if ((u < 0x20 && u != '\n' && u != '\r' && u != '\t') || u > 0x7e)
        failReading (path, "ASCII PLY data holds a binary byte at offset " + std::to_string (c - data.data ()));
    }
}

/** Every element read: list counts sane, faces of at least 3 vertices that exist, one element per ASCII line; the
  * vertices' x, y, z and the faces' index lists into `out`. */
void
readPlyBody (const std::string &path, const std::string &data, std::size_t pos, const PlyHeader &h, std::uint64_t vertices,
             PlyData &out)
{
  const bool ascii = h.format == "ascii", big = h.format == "binary_big_endian";
  const char *p = data.data () + pos, *end = data.data () + data.size ();
  // ASCII PLY is read a line per element (VTK's and PCL's readers): a value is looked for on the element's line only.
  auto blank = [] (char c) { return c == ' ' || c == '\t' || c == '\r'; };
  auto word = [&] (const std::string &what) -> double {
    while (p < end && blank (*p))
      ++p;
    if (p >= end || *p == '\n')
      failReading (path, "truncated: " + what + " missing" + (p < end ? " on its line" : ""));
    char *stop = nullptr;
    const double v = std::strtod (p, &stop);
    // A word ends at a blank or the line's end, as VTK's and PCL's tokenizers split: "10+0" is one word to them
    // (strtod would read 10 and leave "+0" as a second value; VTK then parsed a missing word: strtod on null).
    if (stop == p || (stop < end && !blank (*stop) && *stop != '\n'))
      failReading (path, what + ": '" + printableWord (p, end) + "' is not a number");
    p = stop;
    return v;
  };
  auto value = [&] (const std::string &type, const std::string &what) -> double {
    if (ascii)
      return word (what);
    const int n = plyTypeSize (type);
    if (end - p < n)
      failReading (path, "truncated: " + what + " missing");
    const double v = binaryValue (p, type, big);
    p += n;
    return v;
  };
  // Counts were checked against the bytes present (checkPlyBodySize): reserving them is bounded by the file.
  out.vertices.reserve (std::size_t (vertices));
  int normal_properties = 0;
  for (const auto &e : h.elements)
    if (e.name == "vertex")
      for (const auto &prop : e.properties)
        normal_properties += !prop.list && (prop.name == "nx" || prop.name == "ny" || prop.name == "nz");
  const bool with_normals = normal_properties == 3;
  if (with_normals)
    out.normals.reserve (std::size_t (vertices));
  for (const auto &e : h.elements)
  {
    const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
    if (is_face)
      out.faces.reserve (std::size_t (e.count));
    for (std::uint64_t i = 0; i < e.count; ++i)
    {
      std::array<float, 3> xyz{0.f, 0.f, 0.f}, nxyz{0.f, 0.f, 0.f};
      if (ascii)  // one line per element: VTK's reader takes a blank line for an element of no words and parses
      {           // words that are not there (strtod on garbage; fuzzing)
        while (p < end && blank (*p))
          ++p;
        if (p < end && *p == '\n')
          failReading (path, "ASCII PLY data: the line of " + e.name + " " + std::to_string (i) + " is empty (one element per line)");
      }
      for (const auto &prop : e.properties)
      {
        const std::string what = e.name + " " + std::to_string (i) + " " + prop.name;
        if (!prop.list)
        {
          const double v = value (prop.type, what);
          if (is_vertex && (prop.name == "x" || prop.name == "y" || prop.name == "z"))
            xyz[std::size_t (prop.name[0] - 'x')] = float (v);
          else if (is_vertex && (prop.name == "nx" || prop.name == "ny" || prop.name == "nz"))
            nxyz[std::size_t (prop.name[1] - 'x')] = float (v);
          continue;
        }
        const double n = value (prop.count_type, what + " count");
        if (!(n >= 0) || n > 1e6 || n != double (std::uint64_t (n)))
          failReading (path, what + ": a list of " + std::to_string (n) + " items");
        const bool indices = e.name == "face" && (prop.name == "vertex_indices" || prop.name == "vertex_index");
        if (indices && n < 3)  // VTK's reader frees twice on some of these; a face has at least 3 vertices
          failReading (path, "face " + std::to_string (i) + " has " + std::to_string (int (n)) + " vertices (at least 3)");
        std::vector<std::uint32_t> face;
        if (indices)
          face.reserve (std::size_t (n));
        for (std::uint64_t k = 0; k < std::uint64_t (n); ++k)
        {
          const double v = value (prop.type, what);
          if (!indices)
            continue;
          if (!(v >= 0 && v < double (vertices)) || v != double (std::uint64_t (v)))
            failReading (path, "face " + std::to_string (i) + " refers to vertex " + std::to_string (v) + ", but there are " +
                            std::to_string (vertices) + " vertices");
          face.push_back (std::uint32_t (v));
        }
        if (indices)
          out.faces.push_back (std::move (face));
      }
      if (is_vertex)
        out.vertices.push_back (xyz);
      if (is_vertex && with_normals)
        out.normals.push_back (nxyz);
      if (!ascii)
        continue;
      while (p < end && blank (*p))
        ++p;
      if (p < end && *p != '\n')
        failReading (path, e.name + " " + std::to_string (i) + ": more values on its line than the header's properties");
      if (p < end)
        ++p;  // the line's end
    }
  }
}
} // namespace

PlyData
readPlyFile (const std::string &path)
{
  const std::string data = readWholeFile (path);
  std::size_t pos = 0;
  const PlyHeader h = readPlyHeader (path, data, pos);
  const std::uint64_t vertices = checkPlyElements (path, h.elements);
  if (vertices >= (std::uint64_t (1) << 32))
    failReading (path, "more than 2^32 PLY vertices");
  checkPlyBodySize (path, data, pos, h);
  PlyData out;
  readPlyBody (path, data, pos, h, vertices, out);
  return out;
}

std::uint64_t
checkPlyFile (const std::string &path)
{
  return readPlyFile (path).vertices.size ();
}
} // namespace pcl_neural_sdf
