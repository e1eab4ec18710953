#include <pcl_neural_sdf/freehand/tracked_sequence.h>
#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/printable.h>

#include "freehand/xml_file.h"

#include <boost/property_tree/ptree.hpp>
#include <boost/property_tree/xml_parser.hpp>

#include <vtkImageData.h>
#include <vtkPNGReader.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkUnsignedCharArray.h>
#include <vtkSmartPointer.h>

#include <Eigen/Dense>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sys/stat.h>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
[[noreturn]] void
fail (const std::string &path, const std::string &what)
{
  throw std::runtime_error (path + ": " + what);
}

std::string
trim (const std::string &s)
{
  const auto a = s.find_first_not_of (" \t\r\n");
  if (a == std::string::npos)
    return "";
  const auto b = s.find_last_not_of (" \t\r\n");
  return s.substr (a, b - a + 1);
}

bool
endsWith (const std::string &s, const std::string &suffix)
{
  return s.size () >= suffix.size () && s.compare (s.size () - suffix.size (), suffix.size (), suffix) == 0;
}

std::string
lower (std::string s)
{
  std::transform (s.begin (), s.end (), s.begin (), [] (unsigned char c) { return std::tolower (c); });
  return s;
}


std::string
formatMatrix (const Eigen::Matrix4d &m)
{
  std::ostringstream s;
  s << std::setprecision (12);
  for (int i = 0; i < 16; ++i)
    s << (i ? " " : "") << m (i / 4, i % 4);
  return s.str ();
}

std::vector<std::uint8_t>
inflateAll (const std::string &path, const std::uint8_t *data, std::size_t size, std::size_t expected)
{
  std::vector<std::uint8_t> out (expected);
  z_stream zs{};
  if (inflateInit2 (&zs, 15 + 32) != Z_OK)  // +32: accept zlib and gzip headers
    fail (path, "zlib initialisation failed");
  zs.next_in = const_cast<Bytef *> (data);
  zs.avail_in = static_cast<uInt> (size);
  zs.next_out = out.data ();
  zs.avail_out = static_cast<uInt> (out.size ());
  const int rc = inflate (&zs, Z_FINISH);
  const std::size_t produced = zs.total_out;
  inflateEnd (&zs);
  if (rc == Z_BUF_ERROR && produced == expected)
    fail (path, "compressed data holds more than DimSize announces");
  if (rc != Z_STREAM_END)
    fail (path, "compressed image data is corrupt or truncated (zlib: " + std::string (zs.msg ? zs.msg : "error") + ")");
  if (produced != expected)
    fail (path, "decompressed image data has " + std::to_string (produced) + " bytes, DimSize needs " +
                    std::to_string (expected));
  return out;
}

/** The image sizes a header claims, checked against the bytes that follow before anything is allocated: raw data
  * must be there; deflated data expands at most 1032:1 (zlib's limit) and within zlib's 32-bit counters. */
void
checkImageSize (const std::string &path, long w, long h, long n, std::size_t avail, bool compressed, const std::string &what)
{
  if (w <= 0 || h <= 0 || n < 0 || w > 65536 || h > 65536 || n > 10000000)
    fail (path, "invalid " + what + " " + std::to_string (w) + " " + std::to_string (h) + " " + std::to_string (n) +
                    " (images up to 65536 x 65536, up to 10^7 frames)");
  const double bytes = double (w) * double (h) * double (n);
  if (!compressed && bytes > double (avail))
    fail (path, "truncated: " + std::to_string (avail) + " bytes of image data, " + what + " needs " + std::to_string (std::uint64_t (bytes)));
  if (compressed && (bytes > 1032.0 * double (avail) + 1024 || bytes > 4294967295.0))
    fail (path, what + " needs " + std::to_string (std::uint64_t (bytes)) + " bytes, more than " + std::to_string (avail) +
                    " compressed bytes can hold");
}

std::vector<std::uint8_t>
deflateAll (const std::vector<std::uint8_t> &in, bool gzip)
{
  z_stream zs{};
  deflateInit2 (&zs, Z_DEFAULT_COMPRESSION, Z_DEFLATED, 15 + (gzip ? 16 : 0), 8, Z_DEFAULT_STRATEGY);
  std::vector<std::uint8_t> out (deflateBound (&zs, in.size ()) + 64);
  zs.next_in = const_cast<Bytef *> (in.data ());
  zs.avail_in = static_cast<uInt> (in.size ());
  zs.next_out = out.data ();
  zs.avail_out = static_cast<uInt> (out.size ());
  deflate (&zs, Z_FINISH);
  out.resize (zs.total_out);
  deflateEnd (&zs);
  return out;
}

/** Splits "Seq_Frame0012_ProbeToTrackerTransform" into frame 12 and "ProbeToTrackerTransform". */
bool
frameField (const std::string &key, int &frame, std::string &name)
{
  if (key.rfind ("Seq_Frame", 0) != 0)
    return false;
  const auto us = key.find ('_', 9);
  if (us == std::string::npos)
    return false;
  const std::string num = key.substr (9, us - 9);
  if (num.empty () || !std::all_of (num.begin (), num.end (), ::isdigit))
    return false;
  frame = num.size () > 9 ? std::numeric_limits<int>::max () : std::stoi (num);  // beyond any frame: an error later
  name = key.substr (us + 1);
  return true;
}

void
assignFrameField (TrackedSequence &seq, int frame, const std::string &name, const std::string &value,
                  const std::string &path)
{
  if (frame < 0 || frame >= static_cast<int> (seq.frames.size ()))
    fail (path, "per-frame field for frame " + std::to_string (frame) + " beyond the " +
                    std::to_string (seq.frames.size ()) + " frames of DimSize");
  TrackedFrame &f = seq.frames[frame];
  if (endsWith (name, "TransformStatus"))
    f.transform_ok[name.substr (0, name.size () - 15)] = (value == "OK");
  else if (endsWith (name, "Transform"))
    f.transforms[name.substr (0, name.size () - 9)] = parsePlusMatrix (value, path, "Seq_Frame" + std::to_string (frame) + "_" + name);
  else if (name == "Timestamp")
  {
    char *end = nullptr;
    f.timestamp = std::strtod (value.c_str (), &end);
    if (end == value.c_str ())
      fail (path, "frame " + std::to_string (frame) + " has a malformed Timestamp");
  }
  else if (name == "ImageStatus")
    f.image_ok = (value == "OK");
  else
    f.fields[name] = value;
}

struct Header
{
  std::vector<std::pair<std::string, std::string>> entries;  // in file order
  std::size_t data_offset = 0;
};

std::string
readAll (const std::string &path)
{
  std::ifstream f (path, std::ios::binary);
  if (!f)
    fail (path, "cannot open for reading");
  std::ostringstream s;
  s << f.rdbuf ();
  return s.str ();
}

TrackedSequence
finishSequence (TrackedSequence seq, const std::string &path)
{
  seq.fields["FileUltrasoundImageOrientation"] = seq.orientation;
  try
  {
    reorient (seq, "MF");
  }
  catch (const std::exception &e)
  {
    fail (path, e.what ());
  }
  // Frames must carry a ProbeToTracker (or ImageToReference) transform field, whatever its status.
  for (std::size_t i = 0; i < seq.frames.size (); ++i)
    if (seq.frames[i].transforms.empty ())
      fail (path, "frame " + std::to_string (i) + " has no transform field");
  try
  {
    seq.validate ();
  }
  catch (const std::exception &e)
  {
    fail (path, e.what ());
  }
  return seq;
}

TrackedSequence
readMha (const std::string &path)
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

TrackedSequence
readNrrd (const std::string &path)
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

} // namespace

Eigen::Matrix4d
parsePlusMatrix (const std::string &text, const std::string &path, const std::string &field)
{
  std::istringstream s (text);
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i)
  {
    std::string tok;
    if (!(s >> tok))
      fail (path, "field " + field + " has fewer than 16 numbers");
    char *end = nullptr;
    m (i / 4, i % 4) = std::strtod (tok.c_str (), &end);
    if (end == tok.c_str () || *end != '\0')
      fail (path, "field " + field + " has a non-number '" + tok + "'");
  }
  if (!m.allFinite ())
    fail (path, "field " + field + " has non-finite values");
  return m;
}

void
reorient (TrackedSequence &seq, const std::string &target)
{
  auto axes = [] (const std::string &o, bool &flip_x, bool &flip_y) {
    if (o.size () < 2 || (o[0] != 'M' && o[0] != 'U') || (o[1] != 'F' && o[1] != 'N'))
      throw std::runtime_error ("unknown UltrasoundImageOrientation '" + o + "' (expected MF, UF, MN, UN, optionally + A/D)");
    flip_x = o[0] == 'U';
    flip_y = o[1] == 'N';
  };
  bool fx0, fy0, fx1, fy1;
  axes (seq.orientation, fx0, fy0);
  axes (target, fx1, fy1);
  const bool fx = fx0 != fx1, fy = fy0 != fy1;
  if (fx || fy)
    for (auto &f : seq.frames)
    {
      std::vector<std::uint8_t> out (f.pixels.size ());
      for (int y = 0; y < seq.height; ++y)
        for (int x = 0; x < seq.width; ++x)
          out[std::size_t (fy ? seq.height - 1 - y : y) * seq.width + (fx ? seq.width - 1 - x : x)] =
              f.pixels[std::size_t (y) * seq.width + x];
      f.pixels.swap (out);
    }
  seq.orientation = target.substr (0, 2) + (seq.orientation.size () > 2 ? seq.orientation.substr (2) : "");
}

const Eigen::Matrix4d *
TrackedFrame::validTransform (const std::string &name) const
{
  auto it = transforms.find (name);
  if (it == transforms.end ())
    return nullptr;
  auto st = transform_ok.find (name);
  if (st != transform_ok.end () && !st->second)
    return nullptr;
  return &it->second;
}

bool
isRigid (const Eigen::Matrix4d &m, bool allow_scale, double tol)
{
  if (!m.allFinite () || (m.row (3) - Eigen::RowVector4d (0, 0, 0, 1)).cwiseAbs ().maxCoeff () > 1e-9)
    return false;
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3> ();
  if (allow_scale)
  {
    const Eigen::Vector3d len = r.colwise ().norm ();
    if (!(len.minCoeff () > 0))
      return false;
    const Eigen::Matrix3d u = r * len.cwiseInverse ().asDiagonal ();
    // Calibrations estimated with free scales carry a small shear; allow about 3 degrees.
    return ((u.transpose () * u) - Eigen::Matrix3d::Identity ()).cwiseAbs ().maxCoeff () < std::max (tol, 0.05);
  }
  return ((r.transpose () * r) - Eigen::Matrix3d::Identity ()).cwiseAbs ().maxCoeff () < tol &&
         std::fabs (r.determinant () - 1.0) < 3 * tol;
}

void
TrackedSequence::validate () const
{
  if (width <= 0 || height <= 0)
    throw std::runtime_error ("image size must be positive");
  const std::size_t fs = std::size_t (width) * height;
  for (std::size_t i = 0; i < frames.size (); ++i)
  {
    if (frames[i].pixels.size () != fs)
      throw std::runtime_error ("frame " + std::to_string (i) + " has " + std::to_string (frames[i].pixels.size ()) +
                                " pixels, the sequence's size needs " + std::to_string (fs));
    for (const auto &t : frames[i].transforms)
    {
      const bool scaled = t.first.rfind ("Image", 0) == 0;  // ImageTo* holds the pixel spacing
      if (frames[i].validTransform (t.first) && !isRigid (t.second, scaled))
        throw std::runtime_error ("frame " + std::to_string (i) + ": " + t.first + "Transform is not rigid" +
                                  (scaled ? " (columns not orthogonal)" : " (rotation part not orthonormal)"));
      if (frames[i].validTransform (t.first) && !(t.second.topRightCorner<3, 1> ().norm () < 1e5))
        throw std::runtime_error ("frame " + std::to_string (i) + ": " + t.first + "Transform translation of " +
                                  std::to_string (t.second.topRightCorner<3, 1> ().norm ()) +
                                  " mm is beyond any tracker's range (100 m): wrong units or a corrupt pose");
    }
  }
}

std::string
trackingJumps (const TrackedSequence &seq, const std::string &name, double max_jump_mm, double max_speed_mm_s)
{
  std::ostringstream pairs;
  std::size_t count = 0, previous = 0;
  const Eigen::Matrix4d *last = nullptr;
  for (std::size_t i = 0; i < seq.frames.size (); ++i)
  {
    const Eigen::Matrix4d *t = seq.frames[i].validTransform (name);
    if (!t)
      continue;
    if (last)
    {
      const double jump = (t->topRightCorner<3, 1> () - last->topRightCorner<3, 1> ()).norm ();
      const double dt = seq.frames[i].timestamp - seq.frames[previous].timestamp;
      if (jump > max_jump_mm && (!(dt > 0) || jump / dt > max_speed_mm_s))
      {
        if (++count <= 5)
          pairs << (count > 1 ? ", " : "") << previous << "-" << i << " (" << std::fixed << std::setprecision (0) << jump << " mm)";
      }
    }
    last = t;
    previous = i;
  }
  if (!count)
    return "";
  std::ostringstream s;
  s << name << " jumps by more than " << max_jump_mm << " mm between consecutive frames " << count << " time(s): frames "
    << pairs.str () << (count > 5 ? ", ..." : "") << "; tracking glitches (a lost or swapped marker): check the tracker "
    << "or leave those frames out";
  return s.str ();
}

TrackedSequence
readTrackedSequence (const std::string &path)
{
  const std::string l = lower (path);
  if (endsWith (l, ".mha") || endsWith (l, ".mhd"))
    return readMha (path);
  if (endsWith (l, ".nrrd") || endsWith (l, ".nhdr"))
    return readNrrd (path);
  fail (path, "unsupported sequence format (use .mha or .nrrd, e.g. .igs.mha, .seq.nrrd)");
}

void
writeTrackedSequence (const std::string &path, const TrackedSequence &seq, bool compress)
{
  seq.validate ();
  const bool nrrd = endsWith (lower (path), ".nrrd");
  if (!nrrd && !endsWith (lower (path), ".mha"))
    fail (path, "unsupported sequence format (use .mha or .nrrd)");
  std::vector<std::uint8_t> pixels;
  pixels.reserve (std::size_t (seq.width) * seq.height * seq.frames.size ());
  for (const auto &f : seq.frames)
    pixels.insert (pixels.end (), f.pixels.begin (), f.pixels.end ());
  const std::vector<std::uint8_t> payload = compress ? deflateAll (pixels, nrrd) : pixels;

  std::ostringstream h;
  const std::string sep = nrrd ? ":=" : " = ";
  auto frameLines = [&] {
    for (std::size_t i = 0; i < seq.frames.size (); ++i)
    {
      char prefix[32];
      std::snprintf (prefix, sizeof prefix, "Seq_Frame%04zu_", i);
      const auto &f = seq.frames[i];
      for (const auto &t : f.transforms)
      {
        h << prefix << t.first << "Transform" << sep << formatMatrix (t.second) << "\n";
        auto st = f.transform_ok.find (t.first);
        h << prefix << t.first << "TransformStatus" << sep << ((st == f.transform_ok.end () || st->second) ? "OK" : "INVALID") << "\n";
      }
      for (const auto &kv : f.fields)
        h << prefix << kv.first << sep << kv.second << "\n";
      h << prefix << "Timestamp" << sep << std::setprecision (12) << f.timestamp << "\n";
      h << prefix << "ImageStatus" << sep << (f.image_ok ? "OK" : "INVALID") << "\n";
    }
  };
  if (nrrd)
  {
    h << "NRRD0004\n# written by pcl_neural_sdf\ndimension: 3\nencoding: " << (compress ? "gz" : "raw")
      << "\nendian: little\nkinds: domain domain list\nsizes: " << seq.width << " " << seq.height << " "
      << seq.frames.size () << "\nspace dimension: 2\nspace directions: (1,0) (0,1) none\nspace origin: (0,0)\ntype: uint8\n";
    h << "ultrasound image orientation:=" << seq.orientation << "\n";
    for (const auto &kv : seq.fields)
      h << kv.first << ":=" << kv.second << "\n";
    frameLines ();
    h << "\n";
  }
  else
  {
    h << "ObjectType = Image\nNDims = 3\nAnatomicalOrientation = RAI\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
      << "CenterOfRotation = 0 0 0\nCompressedData = " << (compress ? "True" : "False") << "\n";
    if (compress)
      h << "CompressedDataSize = " << payload.size () << "\n";
    h << "DimSize = " << seq.width << " " << seq.height << " " << seq.frames.size ()
      << "\nKinds = domain domain list\nElementSpacing = 1 1 1\nElementType = MET_UCHAR\nOffset = 0 0 0\n"
      << "TransformMatrix = 1 0 0 0 1 0 0 0 1\nUltrasoundImageOrientation = " << seq.orientation << "\n";
    for (const auto &kv : seq.fields)
      if (kv.first != "ObjectType" && kv.first != "NDims" && kv.first != "AnatomicalOrientation" &&
          kv.first != "BinaryData" && kv.first != "BinaryDataByteOrderMSB" && kv.first != "CenterOfRotation" &&
          kv.first != "Kinds" && kv.first != "ElementSpacing" && kv.first != "Offset" && kv.first != "TransformMatrix")
        h << kv.first << " = " << kv.second << "\n";
    frameLines ();
    h << "ElementDataFile = LOCAL\n";
  }
  std::string bytes = h.str ();
  bytes.append (reinterpret_cast<const char *> (payload.data ()), payload.size ());
  writeFileAtomically (path, bytes);
}

namespace detail
{
namespace
{
/** The deepest element nesting of `text`, scanned as the XML parser reads it: comments, CDATA, processing
  * instructions and declarations skipped, quoted attribute values inside a tag skipped (a value holding "/>" or ">"
  * must not hide an opening tag). Malformed text ends the scan; the parser then reports it. */
int
xmlNestingDepth (const std::string &text)
{
  int depth = 0, deepest = 0;
  std::size_t i = text.find ('<');
  while (i != std::string::npos && i + 1 < text.size ())
  {
    std::size_t end;
    if (text.compare (i, 4, "<!--") == 0)
      end = text.find ("-->", i + 4);
    else if (text.compare (i, 9, "<![CDATA[") == 0)
      end = text.find ("]]>", i + 9);
    else if (text[i + 1] == '?')
      end = text.find ("?>", i + 2);
    else
    {
      char quote = 0;
      for (end = i + 1; end < text.size (); ++end)
      {
        const char c = text[end];
        if (quote)
          quote = c == quote ? 0 : quote;
        else if (c == '"' || c == '\'')
          quote = c;
        else if (c == '>')
          break;
      }
      if (end >= text.size ())
        break;
      if (text[i + 1] == '/')
        --depth;
      else if (text[i + 1] != '!' && text[end - 1] != '/')
        deepest = std::max (deepest, ++depth);
    }
    if (end == std::string::npos)
      break;
    i = text.find ('<', end + 1);
  }
  return deepest;
}
} // namespace

boost::property_tree::ptree
readXmlFile (const std::string &path)
{
  namespace pt = boost::property_tree;
  // Boost's parser recurses once per element: a file nested thousands deep overflows the stack. PLUS files are a
  // few levels deep; the nesting is counted before parsing (tags opened minus closed, comments and <? ?> skipped).
  constexpr int kMaxDepth = 256;
  constexpr std::streamoff kMaxBytes = std::streamoff (1) << 30;
  struct stat st;
  if (::stat (path.c_str (), &st) != 0)
    fail (path, "cannot open for reading");
  if (!S_ISREG (st.st_mode))
    fail (path, "not a regular file (a directory?)");
  if (st.st_size > kMaxBytes)
    fail (path, "larger than 1 GiB, not a PLUS XML file");
  std::ifstream in (path, std::ios::binary);
  if (!in)
    fail (path, "cannot open for reading");
  const std::string text ((std::istreambuf_iterator<char> (in)), std::istreambuf_iterator<char> ());
  if (xmlNestingDepth (text) > kMaxDepth)
    fail (path, "cannot parse XML: nested deeper than " + std::to_string (kMaxDepth) + " elements");
  pt::ptree tree;
  try
  {
    std::istringstream s (text);
    pt::read_xml (s, tree);
  }
  catch (const pt::xml_parser_error &e)
  {
    fail (path, std::string ("cannot parse XML: ") + e.message () + " (line " + std::to_string (e.line ()) + ")");
  }
  return tree;
}
} // namespace detail

Eigen::Matrix4d
readConfigTransform (const std::string &config_path, const std::string &from, const std::string &to, double *error)
{
  namespace pt = boost::property_tree;
  const pt::ptree tree = detail::readXmlFile (config_path);
  const auto root = tree.get_child_optional ("PlusConfiguration");
  if (!root)
    fail (config_path, "not a PLUS configuration (no <PlusConfiguration>)");
  const auto defs = root->get_child_optional ("CoordinateDefinitions");
  if (defs)
    for (const auto &c : *defs)
    {
      if (c.first != "Transform")
        continue;
      const auto attrs = c.second.get_child_optional ("<xmlattr>");
      if (!attrs)
        continue;
      const pt::ptree &a = *attrs;
      if (a.get<std::string> ("From", "") == from && a.get<std::string> ("To", "") == to)
      {
        const Eigen::Matrix4d m = parsePlusMatrix (a.get<std::string> ("Matrix", ""), config_path, from + "To" + to);
        if (error)
          *error = a.get<double> ("Error", -1.0);
        return m;
      }
      if (a.get<std::string> ("From", "") == to && a.get<std::string> ("To", "") == from)
      {
        const Eigen::Matrix4d m = parsePlusMatrix (a.get<std::string> ("Matrix", ""), config_path, to + "To" + from);
        if (error)
          *error = a.get<double> ("Error", -1.0);
        return m.inverse ();
      }
    }
  fail (config_path, "no <Transform From=\"" + from + "\" To=\"" + to + "\"> in <CoordinateDefinitions>");
}

void
writeConfig (const std::string &path,
             const std::vector<std::pair<std::pair<std::string, std::string>, Eigen::Matrix4d>> &transforms,
             const std::vector<double> &errors)
{
  std::ostringstream s;
  s << "<PlusConfiguration version=\"2.1\">\n  <CoordinateDefinitions>\n";
  for (std::size_t i = 0; i < transforms.size (); ++i)
  {
    const auto &t = transforms[i];
    if (!t.second.allFinite () || (i < errors.size () && !std::isfinite (errors[i])))
      fail (path, "not written: the " + t.first.first + "->" + t.first.second + " transform or its error is not finite");
    s << "    <Transform From=\"" << t.first.first << "\" To=\"" << t.first.second << "\" Matrix=\""
      << formatMatrix (t.second) << "\" Error=\"" << (i < errors.size () ? errors[i] : 0.0) << "\" />\n";
  }
  s << "  </CoordinateDefinitions>\n</PlusConfiguration>\n";
  writeFileAtomically (path, s.str ());
}

TrackedSequence
readPngFolder (const std::string &folder)
{
  const std::string csv = folder + "/poses.csv";
  std::ifstream f (csv);
  if (!f)
    fail (csv, "cannot open for reading");
  TrackedSequence seq;
  std::string line;
  std::getline (f, line);  // header
  std::size_t lineno = 1;
  while (std::getline (f, line))
  {
    ++lineno;
    if (trim (line).empty ())
      continue;
    std::replace (line.begin (), line.end (), ',', ' ');
    std::istringstream ls (line);
    std::string file;
    TrackedFrame fr;
    ls >> file >> fr.timestamp;
    std::string rest ((std::istreambuf_iterator<char> (ls)), std::istreambuf_iterator<char> ());
    fr.transforms["ProbeToTracker"] = parsePlusMatrix (rest, csv, "line " + std::to_string (lineno));
    const std::string png = folder + "/" + file;
    if (!std::ifstream (png))
      fail (png, "cannot open for reading (listed on line " + std::to_string (lineno) + " of poses.csv)");
    auto reader = vtkSmartPointer<vtkPNGReader>::New ();
    if (!reader->CanReadFile (png.c_str ()))
      fail (png, "not a PNG file");
    reader->SetFileName (png.c_str ());
    reader->Update ();
    vtkImageData *img = reader->GetOutput ();
    int dims[3];
    img->GetDimensions (dims);
    if (img->GetScalarType () != VTK_UNSIGNED_CHAR)
      fail (png, "only 8-bit PNG masks are supported");
    if (seq.frames.empty ())
    {
      seq.width = dims[0];
      seq.height = dims[1];
    }
    else if (dims[0] != seq.width || dims[1] != seq.height)
      fail (png, "mask size " + std::to_string (dims[0]) + "x" + std::to_string (dims[1]) + " differs from the first mask's");
    const int nc = img->GetNumberOfScalarComponents ();
    const auto *p = static_cast<const std::uint8_t *> (img->GetScalarPointer ());
    fr.pixels.resize (std::size_t (dims[0]) * dims[1]);
    // VTK's image origin is the bottom-left pixel; the mask's first row in memory is the top one.
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x)
        fr.pixels[std::size_t (y) * dims[0] + x] = p[(std::size_t (dims[1] - 1 - y) * dims[0] + x) * nc];
    seq.frames.push_back (std::move (fr));
  }
  if (seq.frames.empty ())
    fail (csv, "lists no frames");
  return finishSequence (std::move (seq), csv);
}

void
writePngFolder (const std::string &folder, const TrackedSequence &seq)
{
  seq.validate ();
  std::ostringstream csv;
  csv << "file,timestamp,m00,m01,m02,m03,m10,m11,m12,m13,m20,m21,m22,m23,m30,m31,m32,m33\n";
  for (std::size_t i = 0; i < seq.frames.size (); ++i)
  {
    const TrackedFrame &f = seq.frames[i];
    const Eigen::Matrix4d *m = f.validTransform ("ProbeToTracker");
    if (!m)
      continue;
    char name[32];
    std::snprintf (name, sizeof name, "frame_%04zu.png", i);
    auto img = vtkSmartPointer<vtkImageData>::New ();
    img->SetDimensions (seq.width, seq.height, 1);
    img->AllocateScalars (VTK_UNSIGNED_CHAR, 1);
    auto *p = static_cast<std::uint8_t *> (img->GetScalarPointer ());
    for (int y = 0; y < seq.height; ++y)
      for (int x = 0; x < seq.width; ++x)
        p[std::size_t (seq.height - 1 - y) * seq.width + x] = f.pixels[std::size_t (y) * seq.width + x];
    writeAtomically (folder + "/" + name, [&] (const std::string &tmp) {
      auto w = vtkSmartPointer<vtkPNGWriter>::New ();
      w->SetFileName (tmp.c_str ());
      w->SetInputData (img);
      w->Write ();
      return w->GetErrorCode () == 0;
    });
    csv << name << "," << std::setprecision (12) << f.timestamp;
    for (int k = 0; k < 16; ++k)
      csv << "," << (*m) (k / 4, k % 4);
    csv << "\n";
  }
  writeFileAtomically (folder + "/poses.csv", csv.str ());
}

} // namespace pcl_neural_sdf
