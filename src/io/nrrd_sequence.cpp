// NRRD (.nrrd, .igs.nrrd, .seq.nrrd): 3D Slicer's sequence file.
#include "io/sequence_format.h"

#include "io/printable.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace detail
{
TrackedSequence
readNrrdSequence (const std::string &path)
{
  const std::string all = readAll (path);
  if (all.rfind ("NRRD", 0) != 0)
    fail (path, "not a NRRD file (no NRRD magic)");
  std::size_t pos = all.find ('\n');
  if (pos == std::string::npos)
    fail (path, "truncated header");
  ++pos;
  std::map<std::string, std::string> fields;
  std::vector<std::pair<std::string, std::string>> kv;
  bool ended = false;
  while (pos < all.size ())
  {
    auto eol = all.find ('\n', pos);
    if (eol == std::string::npos)
      break;
    std::string line = all.substr (pos, eol - pos);
    pos = eol + 1;
    if (!line.empty () && line.back () == '\r')
      line.pop_back ();
    if (line.empty ())
    {
      ended = true;
      break;
    }
    if (line[0] == '#')
      continue;
    const auto kvpos = line.find (":=");
    if (kvpos != std::string::npos)
    {
      kv.emplace_back (trim (line.substr (0, kvpos)), trim (line.substr (kvpos + 2)));
      continue;
    }
    const auto c = line.find (':');
    if (c == std::string::npos)
      fail (path, "malformed header line '" + printable (line, 60) + "'");
    fields[trim (line.substr (0, c))] = trim (line.substr (c + 1));
  }
  if (!ended)
    fail (path, "header does not end with a blank line");
  if (fields.count ("data file"))
    fail (path, "detached NRRD data files are not supported");
  if (fields["type"] != "uint8" && fields["type"] != "uchar" && fields["type"] != "unsigned char")
    fail (path, "type '" + printable (fields["type"], 30) + "' is not supported (masks must be uint8)");
  std::istringstream ss (fields["sizes"]);
  long w = 0, h = 0, n = 1;
  ss >> w >> h;
  if (!(ss >> n))
    n = 1;
  if (w <= 0 || h <= 0 || n < 0)
    fail (path, "invalid sizes '" + printable (fields["sizes"], 60) + "'");
  checkImageSize (path, w, h, n, all.size () - pos, fields["encoding"] == "gz" || fields["encoding"] == "gzip", "sizes");
  TrackedSequence seq;
  seq.width = int (w);
  seq.height = int (h);
  seq.frames.resize (n);
  for (const auto &e : kv)
  {
    int frame;
    std::string name;
    if (frameField (e.first, frame, name))
      assignFrameField (seq, frame, name, e.second, path);
    else if (lower (e.first) == "ultrasound image orientation" || e.first == "UltrasoundImageOrientation")
      seq.orientation = e.second;
    else
      seq.fields[e.first] = e.second;
  }
  const std::size_t expected = std::size_t (w) * h * n;
  const std::uint8_t *data = reinterpret_cast<const std::uint8_t *> (all.data ()) + pos;
  const std::size_t avail = all.size () - pos;
  std::vector<std::uint8_t> pixels;
  const std::string enc = fields["encoding"];
  if (enc == "gz" || enc == "gzip")
    pixels = inflateAll (path, data, avail, expected);
  else if (enc == "raw")
  {
    if (avail < expected)
      fail (path, "truncated: " + std::to_string (avail) + " bytes of image data, sizes need " + std::to_string (expected));
    pixels.assign (data, data + expected);
  }
  else
    fail (path, "encoding '" + printable (enc, 30) + "' is not supported (raw or gz)");
  const std::size_t fs = std::size_t (w) * h;
  for (long i = 0; i < n; ++i)
    seq.frames[i].pixels.assign (pixels.begin () + i * fs, pixels.begin () + (i + 1) * fs);
  return finishSequence (std::move (seq), path);
}

std::string
nrrdHeader (const TrackedSequence &seq, bool compress)
{
  std::ostringstream h;
  h << "NRRD0004\n# written by pcl_neural_sdf\ndimension: 3\nencoding: " << (compress ? "gz" : "raw")
    << "\nendian: little\nkinds: domain domain list\nsizes: " << seq.width << " " << seq.height << " "
    << seq.frames.size () << "\nspace dimension: 2\nspace directions: (1,0) (0,1) none\nspace origin: (0,0)\ntype: uint8\n";
  h << "ultrasound image orientation:=" << seq.orientation << "\n";
  for (const auto &kv : seq.fields)
    h << kv.first << ":=" << kv.second << "\n";
  h << frameFieldLines (seq, ":=") << "\n";
  return h.str ();
}
} // namespace detail
} // namespace pcl_neural_sdf
