// Tracked sequences: MetaImage, NRRD, PNG folder, real PLUS files, bad files.
#include "test_shapes.h"
#include "test_support.h"

#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/filters/voxel_occupancy.h>
#include <pcl_neural_sdf/freehand/majority_occupancy.h>
#include <pcl_neural_sdf/freehand/mask_to_points.h>
#include <pcl_neural_sdf/freehand/tracking_jumps.h>
#include <pcl_neural_sdf/io/plus_config.h>
#include <pcl_neural_sdf/io/png_sequence.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>
#include <pcl_neural_sdf/meshing/iso_surface.h>
#include <pcl_neural_sdf/simulation/sweep_simulator.h>

#include <gtest/gtest.h>

#include <pcl/conversions.h>
#include <pcl/io/vtk_lib_io.h>
#include <Eigen/Geometry>

#include <cctype>
#include <cstdio>
#include <fstream>
#include <set>
#include <tuple>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

using namespace pcl_neural_sdf;
using namespace test_support;

namespace
{
const std::string kPlusData = PNS_SHARED_DATA;

TrackedSequence
smallSequence (int frames = 3)
{
  TrackedSequence s;
  s.width = 7;
  s.height = 5;
  s.orientation = "MFA";
  for (int f = 0; f < frames; ++f)
  {
    TrackedFrame fr;
    fr.pixels.resize (35);
    for (int i = 0; i < 35; ++i)
      fr.pixels[i] = std::uint8_t ((i * 7 + f) % 3);
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity ();
    m.topLeftCorner<3, 3> () = Eigen::AngleAxisd (0.1 * f, Eigen::Vector3d (1, 2, 3).normalized ()).toRotationMatrix ();
    m.topRightCorner<3, 1> () = Eigen::Vector3d (10.5 + f, -20.25, 3.125);
    fr.transforms["ProbeToTracker"] = m;
    fr.transform_ok["ProbeToTracker"] = true;
    fr.transforms["StylusToTracker"] = Eigen::Matrix4d::Identity ();
    fr.transform_ok["StylusToTracker"] = false;
    fr.timestamp = 100.0 + 0.05 * f;
    s.frames.push_back (fr);
  }
  return s;
}

std::string
readFile (const std::string &p)
{
  std::ifstream f (p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf ();
  return s.str ();
}

void
writeFile (const std::string &p, const std::string &s)
{
  std::ofstream (p, std::ios::binary) << s;
}

void
expectErrorMentions (const std::string &path, const std::string &needle)
{
  try
  {
    readTrackedSequence (path);
    FAIL () << "no error for " << path << " (" << needle << ")";
  }
  catch (const std::runtime_error &e)
  {
    const std::string w = e.what ();
    EXPECT_NE (w.find (path), std::string::npos) << w;
    EXPECT_NE (w.find (needle), std::string::npos) << w;
  }
}
} // namespace

TEST (SequenceIO, RoundTripMhaAndNrrdRawAndCompressed)
{
  const TrackedSequence s = smallSequence ();
  for (const std::string &ext : {std::string (".mha"), std::string (".nrrd")})
    for (bool compress : {false, true})
    {
      const std::string p = tempPath (std::string ("rt") + (compress ? "z" : "r") + ".igs" + ext);
      writeTrackedSequence (p, s, compress);
      const TrackedSequence r = readTrackedSequence (p);
      ASSERT_EQ (r.width, 7);
      ASSERT_EQ (r.height, 5);
      ASSERT_EQ (r.frames.size (), 3u);
      EXPECT_EQ (r.orientation, "MFA");  // MF with frames ascending: no flip
      for (int f = 0; f < 3; ++f)
      {
        EXPECT_EQ (r.frames[f].pixels, s.frames[f].pixels);
        EXPECT_LT ((r.frames[f].transforms.at ("ProbeToTracker") - s.frames[f].transforms.at ("ProbeToTracker")).norm (), 1e-9);
        EXPECT_NE (r.frames[f].validTransform ("ProbeToTracker"), nullptr);
        EXPECT_EQ (r.frames[f].validTransform ("StylusToTracker"), nullptr);  // INVALID kept
        EXPECT_NEAR (r.frames[f].timestamp, s.frames[f].timestamp, 1e-9);
      }
      std::remove (p.c_str ());
    }
}

TEST (SequenceIO, OrientationIsConvertedToMF)
{
  TrackedSequence s = smallSequence (1);
  s.orientation = "UN";  // columns from the unmarked side, rows towards the transducer: both axes flipped
  const std::string p = tempPath ("un.igs.mha");
  writeTrackedSequence (p, s, false);
  const TrackedSequence r = readTrackedSequence (p);
  EXPECT_EQ (r.orientation, "MF");
  EXPECT_EQ (r.fields.at ("FileUltrasoundImageOrientation"), "UN");
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x)
      EXPECT_EQ (r.frames[0].pixels[y * 7 + x], s.frames[0].pixels[(4 - y) * 7 + (6 - x)]);
  s.orientation = "XY";
  EXPECT_THROW (reorient (s, "MF"), std::runtime_error);
  std::remove (p.c_str ());
}

TEST (SequenceIO, PngFolderRoundTrip)
{
  const std::string dir = tempPath ("png");
  ::mkdir (dir.c_str (), 0755);
  const TrackedSequence s = smallSequence ();
  writePngFolder (dir, s);
  const TrackedSequence r = readPngFolder (dir);
  ASSERT_EQ (r.frames.size (), 3u);
  EXPECT_EQ (r.width, 7);
  for (int f = 0; f < 3; ++f)
  {
    EXPECT_EQ (r.frames[f].pixels, s.frames[f].pixels);
    EXPECT_LT ((r.frames[f].transforms.at ("ProbeToTracker") - s.frames[f].transforms.at ("ProbeToTracker")).norm (), 1e-9);
  }
  EXPECT_THROW (readPngFolder (dir + "/nothing_here"), std::runtime_error);
}

TEST (SequenceIO, BadFilesAreClearErrors)
{
  const TrackedSequence s = smallSequence ();
  const std::string good = tempPath ("good.igs.mha");
  writeTrackedSequence (good, s, true);
  const std::string bytes = readFile (good);
  // Truncated compressed data.
  const std::string trunc = tempPath ("trunc.igs.mha");
  writeFile (trunc, bytes.substr (0, bytes.size () - 10));
  expectErrorMentions (trunc, "CompressedDataSize");
  // Wrong CompressedDataSize.
  std::string wrong = bytes;
  const auto pos = wrong.find ("CompressedDataSize = ");
  wrong.replace (pos, wrong.find ('\n', pos) - pos, "CompressedDataSize = 12");
  const std::string wrong_p = tempPath ("wrongsize.igs.mha");
  writeFile (wrong_p, wrong);
  expectErrorMentions (wrong_p, "CompressedDataSize");
  // Raw data too short for DimSize (a mask size mismatch).
  const std::string raw = tempPath ("raw.igs.mha");
  writeTrackedSequence (raw, s, false);
  std::string rb = readFile (raw);
  const auto d = rb.find ("DimSize = 7 5 3");
  rb.replace (d, 15, "DimSize = 9 5 3");
  writeFile (raw, rb);
  expectErrorMentions (raw, "truncated");
  // A transform with 15 numbers, and a non-rigid one.
  std::string bad = readFile (good);
  const auto t = bad.find ("Seq_Frame0001_ProbeToTrackerTransform = ");
  const auto e = bad.find ('\n', t);
  const std::string orig = bad.substr (t, e - t);
  bad.replace (t, e - t, "Seq_Frame0001_ProbeToTrackerTransform = 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0");
  const std::string p15 = tempPath ("fifteen.igs.mha");
  writeFile (p15, bad);
  expectErrorMentions (p15, "fewer than 16");
  bad = readFile (good);
  bad.replace (t, e - t, "Seq_Frame0001_ProbeToTrackerTransform = 2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1");
  const std::string pscale = tempPath ("scaled.igs.mha");
  writeFile (pscale, bad);
  expectErrorMentions (pscale, "not rigid");
  // A frame with no transform field at all.
  bad = readFile (good);
  std::string out;
  std::istringstream in (bad.substr (0, bad.find ("ElementDataFile")));
  for (std::string line; std::getline (in, line);)
    if (line.find ("Seq_Frame0002_ProbeToTracker") == std::string::npos && line.find ("Seq_Frame0002_StylusToTracker") == std::string::npos)
      out += line + "\n";
  out += bad.substr (bad.find ("ElementDataFile"));
  const std::string pmiss = tempPath ("missing.igs.mha");
  writeFile (pmiss, out);
  expectErrorMentions (pmiss, "no transform field");
  expectErrorMentions (tempPath ("does_not_exist.igs.mha"), "cannot open");
  for (const auto &p : {good, trunc, wrong_p, raw, p15, pscale, pmiss})
    std::remove (p.c_str ());
}

TEST (SequenceIO, RealPlusNwireSequence)
{
  const std::string mha = kPlusData + "/NwirePhantomFreehand.igs.mha";
  if (!exists (mha))
    GTEST_SKIP () << "no ../shared/data/plus";
  for (const std::string &p : {mha, kPlusData + "/NwirePhantomFreehand.igs.nrrd"})
  {
    const TrackedSequence s = readTrackedSequence (p);
    EXPECT_EQ (s.frames.size (), 97u) << p;
    EXPECT_EQ (s.width, 820);
    EXPECT_EQ (s.height, 616);
    EXPECT_EQ (s.orientation, "MFA");
    const Eigen::Matrix4d &m = s.frames[0].transforms.at ("ProbeToTracker");
    EXPECT_NEAR (m (0, 3), -190.886, 1e-9);
    EXPECT_NEAR (m (2, 3), -1949.07, 1e-9);
    EXPECT_NEAR (m (1, 1), 0.962616, 1e-9);
    EXPECT_NEAR (s.frames[0].timestamp, 345.627957, 1e-9);
    std::size_t stylus_invalid = 0;
    for (const auto &f : s.frames)
      stylus_invalid += (f.validTransform ("StylusToTracker") == nullptr);
    EXPECT_EQ (stylus_invalid, 97u);
  }
  // The mha and the nrrd hold the same pixels.
  const auto a = readTrackedSequence (mha), b = readTrackedSequence (kPlusData + "/NwirePhantomFreehand.igs.nrrd");
  EXPECT_EQ (a.frames[50].pixels, b.frames[50].pixels);
  double err = 0;
  const Eigen::Matrix4d i2p = readConfigTransform (kPlusData + "/PlusDeviceSet_NwirePhantomFreehand_vtkVolumeReconstructorTest2.xml",
                                                   "Image", "Probe", &err);
  EXPECT_NEAR (i2p (0, 3), -103.5322, 1e-9);
  EXPECT_NEAR (i2p (2, 2), 0.0760, 1e-9);
  EXPECT_NEAR (err, 0.508027, 1e-9);
  EXPECT_TRUE (isRigid (i2p, true));
}

TEST (SequenceIO, RealPlusSpineSequenceAndConfigErrors)
{
  const std::string mha = kPlusData + "/SpinePhantomFreehand.igs.mha";
  if (!exists (mha))
    GTEST_SKIP () << "no ../shared/data/plus";
  const TrackedSequence s = readTrackedSequence (mha);
  EXPECT_EQ (s.frames.size (), 21u);
  const std::string cfg = kPlusData + "/PlusDeviceSet_SpinePhantomFreehandReconstructionOnly.xml";
  const Eigen::Matrix4d i2p = readConfigTransform (cfg, "Image", "Probe");
  EXPECT_NEAR (i2p (0, 3), 15.3978, 1e-9);
  // Eq. 1 on the real data: points in the Reference frame exist and are finite.
  MaskToPointCloud m2p;
  m2p.setImageToProbe (i2p);
  m2p.setCoordinateFrame (MaskToPointCloud::Frame::Reference);
  m2p.setFrameInterval (5);
  MaskToPointCloud::Stats st;
  const auto cloud = m2p.compute (s, &st);
  EXPECT_EQ (st.frames_used, 5u);
  EXPECT_GT (cloud->size (), 0u);
  try
  {
    readConfigTransform (cfg, "Image", "Elsewhere");
    FAIL ();
  }
  catch (const std::runtime_error &e)
  {
    EXPECT_NE (std::string (e.what ()).find (cfg), std::string::npos);
  }
}

TEST (TrackedSequenceIo, ImpossibleSizesAndGarbageHeadersAreErrorsBeforeAllocating)
{
  auto expectError = [] (const std::string &name, const std::string &content, const std::string &needle) {
    const std::string p = tempPath (name);
    std::ofstream (p, std::ios::binary) << content;
    try
    {
      readTrackedSequence (p);
      ADD_FAILURE () << name << ": no error";
    }
    catch (const std::runtime_error &e)
    {
      const std::string what = e.what ();
      EXPECT_NE (what.find (needle), std::string::npos) << what;
      EXPECT_NE (what.find (p), std::string::npos) << what;
      for (char c : what)
        EXPECT_TRUE (std::isprint (static_cast<unsigned char> (c))) << name << ": a raw byte in the message";
    }
    std::remove (p.c_str ());
  };
  const std::string head = "ObjectType = Image\nNDims = 3\nElementType = MET_UCHAR\n";
  // A size whose product wraps (it was read as 2 x 4 images), a huge size behind a little compressed data (was
  // std::bad_alloc), a NUL in the header (was accepted), a frame index of 20 digits (was "stoi"), control bytes.
  expectError ("wrap.mha", head + "DimSize = 4611686018427387906 4 57\nElementDataFile = LOCAL\n" + std::string (64, '\0'),
               "invalid DimSize");
  expectError ("bomb.mha", head + "CompressedData = True\nCompressedDataSize = 16\nDimSize = 60000 60000 1000\n"
                                  "ElementDataFile = LOCAL\n" + std::string (16, 'x'),
               "compressed bytes can hold");
  static const char nul[] = "DimSize = 2 2 1\nSeq_Frame0000_Tag = a\0b\nElementDataFile = LOCAL\n";
  expectError ("nul.mha", head + std::string (nul, sizeof nul - 1) + "abcd", "NUL byte");
  expectError ("index.mha", head + "DimSize = 2 2 1\nSeq_Frame00000000000000000001_ProbeToTrackerTransform = 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n"
                                   "ElementDataFile = LOCAL\nabcd",
               "beyond");
  expectError ("garbage.mha", "\x01\x02\x1b[31m\x7f garbage\nElementDataFile = LOCAL\n", "malformed header line");
  expectError ("huge.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw\n\nxx", "invalid sizes");
}

TEST (TrackedSequenceIo, ImpossibleTrackingIsWarnedOrAnError)
{
  SweepSettings s;
  s.frame_spacing_mm = 2.0;
  s.pixel_spacing_mm = 0.5;
  const auto sw = simulateSweep (*Phantom::builtIn ("sphere"), s);
  EXPECT_EQ (trackingJumps (sw.sequence), "");  // a hand's sweep
  // Four views of one probe in one sequence (the self-calibration's input): the view changes are not glitches either.
  std::vector<SweepSettings> views (4, s);
  for (int v = 0; v < 4; ++v)
    views[v].azimuth_deg = 90 * (v % 2), views[v].roll_deg = v < 2 ? 30 : -30;
  EXPECT_EQ (trackingJumps (simulateSweeps (*Phantom::builtIn ("sphere"), views).sequence), "");
  // Odd frames 10 m away: warned with the frame numbers.
  TrackedSequence odd = sw.sequence;
  for (std::size_t i = 1; i < odd.frames.size (); i += 2)
    odd.frames[i].transforms["ProbeToTracker"] (0, 3) += 10000;
  const std::string w = trackingJumps (odd);
  EXPECT_NE (w.find ("frames 0-1 (100"), std::string::npos) << w;
  EXPECT_NE (w.find (", 1-2 ("), std::string::npos) << w;
  EXPECT_NE (w.find (std::to_string (odd.frames.size () - 1) + " time(s)"), std::string::npos) << w;
  // A translation of 10^12 mm is no tracker's: an error.
  TrackedSequence far = sw.sequence;
  far.frames[3].transforms["ProbeToTracker"] (1, 3) = 1e12;
  EXPECT_THROW (far.validate (), std::runtime_error);
}
