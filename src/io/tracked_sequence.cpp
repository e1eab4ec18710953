#include <pcl_neural_sdf/io/tracked_sequence.h>
#include "io/printable.h"
#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/file_read.h>

#include "io/sequence_format.h"

#include <Eigen/Dense>
#include <zlib.h>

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

std::string
readAll (const std::string &path)
{
  return readWholeFile (path);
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

std::string
frameFieldLines (const TrackedSequence &seq, const std::string &sep)
{
  std::ostringstream h;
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
  return h.str ();
}
} // namespace detail

using namespace detail;

Eigen::Matrix4d
parsePlusMatrix (const std::string &text, const std::string &path, const std::string &field)
{
  std::istringstream s (text);
  Eigen::Matrix4d m;
  const std::string name = printable (field, 80);  // the file's bytes: never echoed raw
  for (int i = 0; i < 16; ++i)
  {
    std::string tok;
    if (!(s >> tok))
      fail (path, "field " + name + " has fewer than 16 numbers");
    char *end = nullptr;
    m (i / 4, i % 4) = std::strtod (tok.c_str (), &end);
    if (end == tok.c_str () || *end != '\0')
      fail (path, "field " + name + " has a non-number '" + printable (tok) + "'");
  }
  std::string extra;
  if (s >> extra)
    fail (path, "field " + name + " has more than 16 numbers");
  if (!m.allFinite ())
    fail (path, "field " + name + " has non-finite values");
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

TrackedSequence
readTrackedSequence (const std::string &path)
{
  const std::string l = lower (path);
  if (endsWith (l, ".mha") || endsWith (l, ".mhd"))
    return readMetaImageSequence (path);
  if (endsWith (l, ".nrrd") || endsWith (l, ".nhdr"))
    return readNrrdSequence (path);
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
  std::string bytes = nrrd ? nrrdHeader (seq, compress) : metaImageHeader (seq, compress, payload.size ());
  bytes.append (reinterpret_cast<const char *> (payload.data ()), payload.size ());
  writeFileAtomically (path, bytes);
}
} // namespace pcl_neural_sdf
