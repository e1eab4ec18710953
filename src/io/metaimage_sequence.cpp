// MetaImage (.mha, .igs.mha, .seq.mha): PLUS's sequence file.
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
readMetaImageSequence (const std::string &path)
{
  const std::string all = readAll (path);
  Header h;
  std::size_t pos = 0;
  bool local = false;
  while (pos < all.size ())
  {
    const auto eol = all.find ('\n', pos);
    if (eol == std::string::npos)
      fail (path, "header does not end with ElementDataFile = LOCAL");
    const std::string line = all.substr (pos, eol - pos);
    pos = eol + 1;
    const auto eq = line.find ('=');
    if (eq == std::string::npos)
    {
      if (trim (line).empty ())
        continue;
      fail (path, "malformed header line '" + printable (trim (line), 60) + "'");
    }
    const std::string key = trim (line.substr (0, eq)), value = trim (line.substr (eq + 1));
    if (key == "ElementDataFile")
    {
      if (value != "LOCAL")
        fail (path, "only ElementDataFile = LOCAL is supported, not '" + printable (value, 60) + "'");
      local = true;
      break;
    }
    h.entries.emplace_back (key, value);
  }
  if (!local)
    fail (path, "header does not end with ElementDataFile = LOCAL");
  if (all.find ('\0') < pos)
    fail (path, "header holds a NUL byte (not a text header)");
  h.data_offset = pos;

  TrackedSequence seq;
  std::map<std::string, std::string> m;
  for (const auto &e : h.entries)
    m[e.first] = e.second;
  if (!m.count ("DimSize"))
    fail (path, "no DimSize field");
  std::istringstream ds (m["DimSize"]);
  long w = 0, hh = 0, n = 1;
  ds >> w >> hh;
  if (!(ds >> n))
    n = 1;
  if (w <= 0 || hh <= 0 || n < 0)
    fail (path, "invalid DimSize '" + printable (m["DimSize"], 60) + "'");
  checkImageSize (path, w, hh, n, all.size () - h.data_offset,
                  m.count ("CompressedData") && lower (m["CompressedData"]) == "true", "DimSize");
  if (m.count ("ElementType") && m["ElementType"] != "MET_UCHAR")
    fail (path, "ElementType " + printable (m["ElementType"], 30) + " is not supported (masks must be MET_UCHAR)");
  if (m.count ("ElementNumberOfChannels") && m["ElementNumberOfChannels"] != "1")
    fail (path, "multi-channel images are not supported");
  seq.width = int (w);
  seq.height = int (hh);
  seq.frames.resize (n);
  if (m.count ("UltrasoundImageOrientation"))
    seq.orientation = m["UltrasoundImageOrientation"];
  for (const auto &e : h.entries)
  {
    int frame;
    std::string name;
    if (frameField (e.first, frame, name))
      assignFrameField (seq, frame, name, e.second, path);
    else if (e.first != "DimSize" && e.first != "UltrasoundImageOrientation" && e.first != "CompressedData" &&
             e.first != "CompressedDataSize" && e.first != "ElementType" && e.first != "NDims")
      seq.fields[e.first] = e.second;
  }
  const std::size_t expected = std::size_t (w) * hh * n;
  const std::uint8_t *data = reinterpret_cast<const std::uint8_t *> (all.data ()) + h.data_offset;
  const std::size_t avail = all.size () - h.data_offset;
  std::vector<std::uint8_t> pixels;
  if (m.count ("CompressedData") && lower (m["CompressedData"]) == "true")
  {
    if (!m.count ("CompressedDataSize"))
      fail (path, "CompressedData = True without CompressedDataSize");
    const long cs = std::atol (m["CompressedDataSize"].c_str ());
    if (cs <= 0 || std::size_t (cs) != avail)
      fail (path, "CompressedDataSize = " + m["CompressedDataSize"] + " but " + std::to_string (avail) +
                      " bytes of data follow the header");
    pixels = inflateAll (path, data, avail, expected);
  }
  else
  {
    if (avail < expected)
      fail (path, "truncated: " + std::to_string (avail) + " bytes of image data, DimSize needs " + std::to_string (expected));
    pixels.assign (data, data + expected);
  }
  const std::size_t fs = std::size_t (w) * hh;
  for (long i = 0; i < n; ++i)
    seq.frames[i].pixels.assign (pixels.begin () + i * fs, pixels.begin () + (i + 1) * fs);
  return finishSequence (std::move (seq), path);
}

std::string
metaImageHeader (const TrackedSequence &seq, bool compress, std::size_t payload_size)
{
  std::ostringstream h;
  h << "ObjectType = Image\nNDims = 3\nAnatomicalOrientation = RAI\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
    << "CenterOfRotation = 0 0 0\nCompressedData = " << (compress ? "True" : "False") << "\n";
  if (compress)
    h << "CompressedDataSize = " << payload_size << "\n";
  h << "DimSize = " << seq.width << " " << seq.height << " " << seq.frames.size ()
    << "\nKinds = domain domain list\nElementSpacing = 1 1 1\nElementType = MET_UCHAR\nOffset = 0 0 0\n"
    << "TransformMatrix = 1 0 0 0 1 0 0 0 1\nUltrasoundImageOrientation = " << seq.orientation << "\n";
  for (const auto &kv : seq.fields)
    if (kv.first != "ObjectType" && kv.first != "NDims" && kv.first != "AnatomicalOrientation" &&
        kv.first != "BinaryData" && kv.first != "BinaryDataByteOrderMSB" && kv.first != "CenterOfRotation" &&
        kv.first != "Kinds" && kv.first != "ElementSpacing" && kv.first != "Offset" && kv.first != "TransformMatrix")
      h << kv.first << " = " << kv.second << "\n";
  h << frameFieldLines (seq, " = ") << "ElementDataFile = LOCAL\n";
  return h.str ();
}
} // namespace detail
} // namespace pcl_neural_sdf
