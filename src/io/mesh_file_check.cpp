// Structure checks of mesh files before VTK reads them: VTK 9.1's PLY reader frees twice on a truncated file or one
// whose face indices exceed its vertices, and VTK's readers allocate what a header claims. Each check walks the file
// (no allocation beyond the file itself) and throws std::runtime_error naming the file and the problem.
#include <pcl_neural_sdf/io/mesh_file_check.h>
#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/printable.h>

#include <pcl_neural_sdf/io/file_read.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace pcl_neural_sdf
{
namespace
{
[[noreturn]] void
fail (const std::string &path, const std::string &what)
{
  throw std::runtime_error (path + ": " + what);
}

std::uint64_t
fileSize (const std::string &path)
{
  return regularFileSize (path);
}

std::string
readAll (const std::string &path)
{
  std::ifstream f (path, std::ios::binary);
  if (!f)
    fail (path, "cannot open for reading");
  return std::string ((std::istreambuf_iterator<char> (f)), std::istreambuf_iterator<char> ());
}

/** The word at p (up to 12 characters) for an error message, control bytes as '?': a garbage file never reaches the
  * terminal raw. */
std::string
printableToken (const char *p, const char *end)
{
  while (p < end && std::isspace (static_cast<unsigned char> (*p)))
    ++p;
  std::string token;
  for (; p < end && token.size () < 12 && !std::isspace (static_cast<unsigned char> (*p)); ++p)
    token += std::isprint (static_cast<unsigned char> (*p)) ? *p : '?';
  return token;
}

/** A whole non-negative number, or an error naming `what`. */
std::uint64_t
count (const std::string &path, const std::string &word, const std::string &what)
{
  if (word.empty () || !std::isdigit (static_cast<unsigned char> (word[0])))
    fail (path, what + " '" + word + "' is not a count");
  errno = 0;
  char *end = nullptr;
  const unsigned long long v = std::strtoull (word.c_str (), &end, 10);
  if (*end != '\0' || errno != 0)
    fail (path, what + " '" + word + "' is not a count");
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
      fail (path, "truncated PLY header (no end_header)");
    std::string line = data.substr (pos, eol - pos);
    pos = eol + 1;
    if (!line.empty () && line.back () == '\r')
      line.pop_back ();
    for (char c : line)  // the readers split a header line at a CR or NUL where this check would not
      if (static_cast<unsigned char> (c) < 0x20 && c != '\t')
        fail (path, "PLY header line holds a control byte");
    return line;
  };
  if (nextLine () != "ply")
    fail (path, "not a PLY file (no 'ply' magic line)");
  PlyHeader h;
  std::string &format = h.format;
  std::vector<PlyElement> &elements = h.elements;
  for (int lines = 0;; ++lines)
  {
    if (lines > 10000)
      fail (path, "PLY header of more than 10000 lines");
    const std::string line = nextLine ();
    std::istringstream ls (line);
    std::string key;
    ls >> key;
    if (key.empty ())  // VTK's header parser reads a line of no words as one and corrupts its state (ply_close freed garbage; fuzzing)
      fail (path, "PLY header line " + std::to_string (lines + 2) + " is empty");
    if (key == "end_header")
      break;
    if (key == "format")
    {
      if (!format.empty ())
        fail (path, "PLY format line given twice");
      std::string version;
      ls >> format >> version;
      if (version != "1.0")
        fail (path, "PLY version '" + printable (version) + "' is not 1.0");
    }
    else if (key == "element")
    {
      PlyElement e;
      std::string n;
      ls >> e.name >> n;
      if (e.name.empty () || !std::isalpha (static_cast<unsigned char> (e.name[0])))
        fail (path, "PLY element name '" + printable (e.name) + "' is not a name");
      e.count = count (path, n, "PLY element " + printable (e.name) + " count");
      for (const auto &other : elements)
        if (other.name == e.name)
          fail (path, "PLY element " + printable (e.name) + " declared twice");
      elements.push_back (e);
    }
    else if (key == "property")
    {
      if (elements.empty ())
        fail (path, "PLY property before any element");
      PlyProperty p;
      std::string t;
      ls >> t;
      if (t == "list")
      {
        p.list = true;
        ls >> p.count_type >> p.type >> p.name;
        if (!plyTypeSize (p.count_type) || p.count_type == "float" || p.count_type == "double")
          fail (path, "PLY list count type '" + printable (p.count_type) + "' is not an integer type");
      }
      else
        p.type = t, ls >> p.name;
      if (!plyTypeSize (p.type))
        fail (path, "unknown PLY property type '" + printable (p.type) + "'");
      std::string extra;
      if (p.name.empty () || (ls >> extra))  // VTK reads the name from a word that is not there (strdup of garbage; fuzzing)
        fail (path, "PLY property line '" + printable (line) + "' needs exactly one name after its type(s)");
      for (const auto &other : elements.back ().properties)
        if (other.name == p.name)
          fail (path, "PLY property " + printable (p.name) + " declared twice in element " + printable (elements.back ().name));
      elements.back ().properties.push_back (p);
    }
    else if (key != "comment" && key != "obj_info" && !key.empty ())
      fail (path, "unexpected PLY header line starting '" + printable (line) + "'");
  }
  for (const auto &e : elements)  // VTK's reader frees garbage for an element without properties
    if (e.properties.empty ())
      fail (path, "PLY element " + printable (e.name) + " has no properties");
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
    fail (path, "unknown PLY format '" + printable (format) + "'");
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
      fail (path, "PLY vertex property " + printable (p.name) +
                        " is a list (PCL's reader asserts on it)");
    xyz += p.name == "x" || p.name == "y" || p.name == "z";
  }
  if (xyz != 3)
    fail (path, "no PLY 'vertex' element with x, y and z properties");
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
          fail (path, "PLY face property " + p.name + " is not a list");
        ++lists;
      }
    if (lists != 1)
      fail (path, "PLY face element needs one vertex_indices list, has " + std::to_string (lists));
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
      fail (path, "truncated: the header claims " + std::to_string (e.count) + " " + e.name + " elements, more than the file holds");
    minimum += e.count * item;
  }
  if (minimum > size - pos)
    fail (path, "truncated: the header claims more data than the file holds");
  const char *p = data.data () + pos, *end = data.data () + data.size ();
  // VTK's ASCII tokenizer runs past a NUL or other binary byte (strtol on a dangling word).
  if (ascii)
    for (const char *c = p; c < end; ++c)
    {
      const unsigned char u = static_cast<unsigned char> (*c);
      if ((u < 0x20 && u != '\n' && u != '\r' && u != '\t') || u > 0x7e)
        fail (path, "ASCII PLY data holds a binary byte at offset " + std::to_string (c - data.data ()));
    }
}

/** Every element walked: list counts sane, faces of at least 3 vertices that exist, one element per ASCII line. */
void
walkPlyBody (const std::string &path, const std::string &data, std::size_t pos, const PlyHeader &h, std::uint64_t vertices)
{
  const bool ascii = h.format == "ascii", big = h.format == "binary_big_endian";
  const char *p = data.data () + pos, *end = data.data () + data.size ();
  // ASCII PLY is read a line per element (VTK's and PCL's readers): a value is looked for on the element's line only.
  auto blank = [] (char c) { return c == ' ' || c == '\t' || c == '\r'; };
  auto word = [&] (const std::string &what) -> double {
    while (p < end && blank (*p))
      ++p;
    if (p >= end || *p == '\n')
      fail (path, "truncated: " + what + " missing" + (p < end ? " on its line" : ""));
    char *stop = nullptr;
    const double v = std::strtod (p, &stop);
    // A word ends at a blank or the line's end, as VTK's and PCL's tokenizers split: "10+0" is one word to them
    // (strtod would read 10 and leave "+0" as a second value; VTK then parsed a missing word: strtod on null).
    if (stop == p || (stop < end && !blank (*stop) && *stop != '\n'))
      fail (path, what + ": '" + printableToken (p, end) + "' is not a number");
    p = stop;
    return v;
  };
  auto value = [&] (const std::string &type, const std::string &what) -> double {
    if (ascii)
      return word (what);
    const int n = plyTypeSize (type);
    if (end - p < n)
      fail (path, "truncated: " + what + " missing");
    const double v = binaryValue (p, type, big);
    p += n;
    return v;
  };
  for (const auto &e : h.elements)
    for (std::uint64_t i = 0; i < e.count; ++i)
    {
      if (ascii)  // one line per element: VTK's reader takes a blank line for an element of no words and parses
      {           // words that are not there (strtod on garbage; fuzzing)
        while (p < end && blank (*p))
          ++p;
        if (p < end && *p == '\n')
          fail (path, "ASCII PLY data: the line of " + e.name + " " + std::to_string (i) + " is empty (one element per line)");
      }
      for (const auto &prop : e.properties)
      {
        const std::string what = e.name + " " + std::to_string (i) + " " + prop.name;
        if (!prop.list)
        {
          if (ascii)
            word (what);
          else if (end - p < plyTypeSize (prop.type))
            fail (path, "truncated: " + what + " missing");
          else
            p += plyTypeSize (prop.type);
          continue;
        }
        const double n = value (prop.count_type, what + " count");
        if (!(n >= 0) || n > 1e6 || n != double (std::uint64_t (n)))
          fail (path, what + ": a list of " + std::to_string (n) + " items");
        const bool indices = e.name == "face" && (prop.name == "vertex_indices" || prop.name == "vertex_index");
        if (indices && n < 3)  // VTK's reader frees twice on some of these; a face has at least 3 vertices
          fail (path, "face " + std::to_string (i) + " has " + std::to_string (int (n)) + " vertices (at least 3)");
        for (std::uint64_t k = 0; k < std::uint64_t (n); ++k)
        {
          const double v = value (prop.type, what);
          if (indices && !(v >= 0 && v < double (vertices)))
            fail (path, "face " + std::to_string (i) + " refers to vertex " + std::to_string (v) + ", but there are " +
                            std::to_string (vertices) + " vertices");
        }
      }
      if (!ascii)
        continue;
      while (p < end && blank (*p))
        ++p;
      if (p < end && *p != '\n')
        fail (path, e.name + " " + std::to_string (i) + ": more values on its line than the header's properties");
      if (p < end)
        ++p;  // the line's end
    }
}
} // namespace

std::uint64_t
checkPlyFile (const std::string &path)
{
  const std::uint64_t size = fileSize (path);
  const std::string data = readAll (path);
  if (data.size () != size)
    fail (path, "could not be read whole");
  std::size_t pos = 0;
  const PlyHeader h = readPlyHeader (path, data, pos);
  const std::uint64_t vertices = checkPlyElements (path, h.elements);
  checkPlyBodySize (path, data, pos, h);
  walkPlyBody (path, data, pos, h, vertices);
  return vertices;
}

void
checkObjFile (const std::string &path)
{
  fileSize (path);
  // VTK's OBJ reader (behind PCL's) crashes on a face whose texture or normal index has no vt / vn line, and on an
  // empty index ("f 1/ 2/ 3/"); PCL's and VTK's readers take "nan" and words as numbers or zeros. First the element
  // counts (and finite vertices), then every index of every face, line and point against them.
  std::ifstream f (path);
  std::string line;
  std::uint64_t lineno = 0;
  std::uint64_t total[3] = {0, 0, 0};  // v, vt, vn
  const auto kind = [] (const std::string &key) { return key == "v" ? 0 : key == "vt" ? 1 : key == "vn" ? 2 : -1; };
  while (std::getline (f, line))
  {
    ++lineno;
    std::istringstream ls (line);
    std::string key;
    ls >> key;
    const int k = kind (key);
    if (k < 0)
      continue;
    ++total[k];
    if (k != 0)
      continue;
    const std::string rest = line.substr (line.find ('v') + 1);
    const char *c = rest.c_str ();
    for (int d = 0; d < 3; ++d)
    {
      char *end = nullptr;
      const double x = std::strtod (c, &end);
      if (end == c || !std::isfinite (x))
        fail (path, "line " + std::to_string (lineno) + ": vertex coordinate '" +
                        printableToken (c, rest.c_str () + rest.size ()) + "' is not a finite number");
      c = end;
    }
  }
  static const char *const names[3] = {"vertex", "texture coordinate", "normal"};
  static const char *const plural[3] = {"vertices", "texture coordinates", "normals"};
  f.clear ();
  f.seekg (0);
  lineno = 0;
  std::uint64_t seen[3] = {0, 0, 0};
  while (std::getline (f, line))
  {
    ++lineno;
    std::istringstream ls (line);
    std::string key, word;
    ls >> key;
    const int k = kind (key);
    if (k >= 0)
      ++seen[k];
    if (key != "f" && key != "l" && key != "p")
      continue;
    const std::string where = "line " + std::to_string (lineno) + ": ";
    while (ls >> word)
    {
      // v, v/t, v//n or v/t/n: 1-based, negative counts back from the elements read so far.
      std::size_t start = 0;
      for (int part = 0; part < 3 && start <= word.size (); ++part)
      {
        const std::size_t slash = std::min (word.find ('/', start), word.size ());
        const std::string index = word.substr (start, slash - start);
        const bool last = slash == word.size ();
        start = slash + 1;
        if (index.empty () && part == 1 && !last)
          continue;  // "v//n"
        char *end = nullptr;
        const long long i = std::strtoll (index.c_str (), &end, 10);
        if (index.empty () || *end != '\0')
          fail (path, where + "face index '" + printable (word) +
                          "' is not v, v/t, v//n or v/t/n");
        const long long resolved = i < 0 ? (long long) (seen[part]) + i + 1 : i;
        if (i == 0 || resolved < 1 || resolved > (long long) (total[part]))
          fail (path, where + "face refers to " + names[part] + " " + std::to_string (i) + ", but there are " +
                          std::to_string (total[part]) + " " + plural[part]);
        if (last)
          break;
        if (part == 2)
          fail (path, where + "face index '" + printable (word) +
                          "' has more than three parts");
      }
    }
  }
}

void
checkStlFile (const std::string &path)
{
  const std::uint64_t size = fileSize (path);
  std::ifstream f (path, std::ios::binary);
  char head[256] = {0};
  f.read (head, sizeof head);
  const std::size_t got = std::size_t (f.gcount ());
  // ASCII or binary as VTK's reader decides it (vtksys::SystemTools::DetectFileType: 5 % or more of the first 256
  // bytes outside printable ASCII, tab, CR and LF is binary), whatever the file starts with: a "solid" header with
  // binary bytes after it is read as binary, with the triangle count of bytes 80-83.
  std::size_t text = 0;
  for (std::size_t i = 0; i < got; ++i)
  {
    const unsigned char c = static_cast<unsigned char> (head[i]);
    text += c == '\n' || c == '\r' || c == '\t' || (c >= 0x20 && c <= 0x7f);
  }
  if (got == 0)
    fail (path, "empty STL file");
  if (double (got - text) / double (got) < 0.05)
    return;  // ASCII: VTK's reader parses words and stops at the end
  if (size < 84)
    fail (path, "truncated STL (" + std::to_string (size) + " bytes, a binary STL has at least 84)");
  std::uint32_t n = 0;
  std::memcpy (&n, head + 80, 4);
  if (84 + 50 * std::uint64_t (n) != size)
    fail (path, "binary STL claims " + std::to_string (n) + " triangles, the file holds " + std::to_string ((size - 84) / 50) +
                    (((size - 84) % 50) ? " and a partial one" : ""));
}

void
checkMeshFile (const std::string &path)
{
  const std::string ext = lowerExtension (path);
  if (ext == ".ply")
    checkPlyFile (path);
  else if (ext == ".stl")
    checkStlFile (path);
  else if (ext == ".obj")
    checkObjFile (path);
}

} // namespace pcl_neural_sdf
