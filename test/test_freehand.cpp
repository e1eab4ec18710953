// Freehand input: sequence I/O (and the real PLUS files), Eq. 1, the voxel filters, the simulator, the ISO-surface.
#include "test_shapes.h"

#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/filters/voxel_occupancy.h>
#include <pcl_neural_sdf/freehand/majority_occupancy.h>
#include <pcl_neural_sdf/freehand/mask_to_points.h>
#include <pcl_neural_sdf/freehand/tracked_sequence.h>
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

namespace
{
const std::string kPlusData = PNS_SHARED_DATA;

bool
exists (const std::string &p)
{
  struct stat st;
  return ::stat (p.c_str (), &st) == 0;
}

std::string
tempPath (const std::string &name)
{
  return ::testing::TempDir () + "pns_fh_" + std::to_string (::getpid ()) + "_" + name;
}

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

// ---- sequence I/O ---------------------------------------------------------------------------------------------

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

// ---- Eq. 1 ------------------------------------------------------------------------------------------------------

TEST (Eq1, HandComputedPixelAndSkippedFrames)
{
  TrackedSequence s;
  s.width = 4;
  s.height = 3;
  TrackedFrame f;
  f.pixels.assign (12, 0);
  f.pixels[1 * 4 + 2] = 1;  // x = 2 (column), y = 1 (row)
  Eigen::Matrix4d p2t = Eigen::Matrix4d::Identity ();
  p2t.topLeftCorner<3, 3> () = Eigen::AngleAxisd (M_PI / 2, Eigen::Vector3d::UnitZ ()).toRotationMatrix ();
  p2t.topRightCorner<3, 1> () = Eigen::Vector3d (100, 200, 300);
  f.transforms["ProbeToTracker"] = p2t;
  f.transform_ok["ProbeToTracker"] = true;
  s.frames.push_back (f);
  TrackedFrame bad = f;
  bad.transform_ok["ProbeToTracker"] = false;
  s.frames.push_back (bad);
  // ImageToProbe: 0.5 mm/pixel along x, 0.25 mm along y, offset (1, 2, 3).
  Eigen::Matrix4d mc = Eigen::Matrix4d::Identity ();
  mc (0, 0) = 0.5;
  mc (1, 1) = 0.25;
  mc.topRightCorner<3, 1> () = Eigen::Vector3d (1, 2, 3);
  MaskToPointCloud m2p;
  m2p.setImageToProbe (mc);
  MaskToPointCloud::Stats st;
  const auto c = m2p.compute (s, &st);
  ASSERT_EQ (c->size (), 1u);
  // probe = (0.5·2 + 1, 0.25·1 + 2, 3) = (2, 2.25, 3); rotate 90° about z: (−2.25, 2, 3); + (100, 200, 300).
  EXPECT_NEAR ((*c)[0].x, 97.75f, 1e-4);
  EXPECT_NEAR ((*c)[0].y, 202.f, 1e-4);
  EXPECT_NEAR ((*c)[0].z, 303.f, 1e-4);
  EXPECT_EQ (st.frames_used, 1u);
  EXPECT_EQ (st.frames_invalid, 1u);
  // Reference frame: ReferenceToTracker = translation (100, 200, 300) ⇒ the point minus it.
  Eigen::Matrix4d r2t = Eigen::Matrix4d::Identity ();
  r2t.topRightCorner<3, 1> () = Eigen::Vector3d (100, 200, 300);
  s.frames[0].transforms["ReferenceToTracker"] = r2t;
  m2p.setCoordinateFrame (MaskToPointCloud::Frame::Reference);
  const auto cr = m2p.compute (s);
  ASSERT_EQ (cr->size (), 1u);
  EXPECT_NEAR (cr->at (0).x, -2.25f, 1e-4);
  // Clip rectangle and labels exclude the pixel.
  m2p.setCoordinateFrame (MaskToPointCloud::Frame::Tracker);
  m2p.setClipRectangle (0, 0, 2, 3);
  EXPECT_EQ (m2p.compute (s)->size (), 0u);
  m2p.setClipRectangle (0, 0, 0, 0);
  m2p.setLabels ({2});
  EXPECT_EQ (m2p.compute (s)->size (), 0u);
  // A fan: apex at (2, -10), radii 10.5..12, ±10°: pixel (2, 1) is at radius 11, angle 0 → kept; a narrower
  // radius range drops it.
  m2p.setLabels ({});
  m2p.setFanMask (2, -10, 10.5, 12, -10, 10);
  EXPECT_EQ (m2p.compute (s)->size (), 1u);
  m2p.setFanMask (2, -10, 11.5, 12, -10, 10);
  EXPECT_EQ (m2p.compute (s)->size (), 0u);
  m2p.setFanMask (2, -10, 10.5, 12, 5, 10);
  EXPECT_EQ (m2p.compute (s)->size (), 0u);
  // A degenerate calibration is refused.
  m2p.setImageToProbe (Eigen::Matrix4d::Zero ());
  EXPECT_THROW (m2p.compute (s), std::runtime_error);
}

// ---- voxel filters ----------------------------------------------------------------------------------------------

TEST (VoxelFilter, CountsCentresMinimumAndBoundary)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr c (new pcl::PointCloud<pcl::PointXYZ>);
  // Three points in voxel (0,0,0) of a 0.5 grid at origin (0,0,0), one in voxel (2,0,0).
  c->push_back (pcl::PointXYZ (0.1f, 0.1f, 0.1f));
  c->push_back (pcl::PointXYZ (0.4f, 0.2f, 0.3f));
  c->push_back (pcl::PointXYZ (0.2f, 0.45f, 0.01f));
  c->push_back (pcl::PointXYZ (1.2f, 0.3f, 0.3f));
  pcl::VoxelGridOccupancy<pcl::PointXYZ> vg;
  vg.setInputCloud (c);
  vg.setLeafSize (0.5);
  pcl::PointCloud<pcl::PointXYZ> out;
  vg.filter (out);
  ASSERT_EQ (out.size (), 2u);
  EXPECT_NEAR (out[0].x, 0.25f, 1e-6);
  EXPECT_NEAR (out[0].y, 0.25f, 1e-6);
  EXPECT_NEAR (out[1].x, 1.25f, 1e-6);
  const auto &v = vg.getOccupancy ();
  std::uint32_t total = 0, max = 0;
  for (auto n : v.counts)
  {
    total += n;
    max = std::max (max, n);
  }
  EXPECT_EQ (total, 4u);
  EXPECT_EQ (max, 3u);
  vg.setMinimumCount (2);
  vg.filter (out);
  EXPECT_EQ (out.size (), 1u);
  // A fixed origin shifts the grid.
  vg.setMinimumCount (1);
  vg.setGridOrigin (Eigen::Vector3d (0.25, 0, 0));
  vg.filter (out);
  EXPECT_NEAR (out[0].x, 0.0f, 1e-6);  // voxel [-0.25, 0.25) holds x = 0.1 and 0.2
}

TEST (VoxelFilter, SmallComponentsAreSpeckleAndDropped)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr c (new pcl::PointCloud<pcl::PointXYZ>);
  for (int i = 0; i < 6; ++i)  // a 6x6x6 block of 1 mm voxels: the object
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 6; ++k)
        c->push_back (pcl::PointXYZ (i + 0.5f, j + 0.5f, k + 0.5f));
  c->push_back (pcl::PointXYZ (20.5f, 0.5f, 0.5f));  // a 2-voxel blob, diagonal neighbours (26-connected)
  c->push_back (pcl::PointXYZ (21.5f, 1.5f, 1.5f));
  c->push_back (pcl::PointXYZ (0.5f, 30.5f, 0.5f));  // a single voxel
  c->push_back (pcl::PointXYZ (6.5f, 6.5f, 6.5f));   // touches the block's corner: part of it
  pcl::VoxelGridOccupancy<pcl::PointXYZ> vg;
  vg.setInputCloud (c);
  vg.setLeafSize (1.0);
  pcl::PointCloud<pcl::PointXYZ> out;
  vg.filter (out);
  EXPECT_EQ (out.size (), 216u + 4u);
  vg.setMinimumComponentSize (3);
  vg.filter (out);
  EXPECT_EQ (out.size (), 217u);
  for (const auto &p : out)
    EXPECT_LT (p.x, 7.0f);
  std::uint32_t total = 0;  // the occupancy (for the ISO-surface) is cleaned too
  for (auto n : vg.getOccupancy ().counts)
    total += n;
  EXPECT_EQ (total, 217u);
  vg.setMinimumComponentSize (218);  // larger than everything: nothing is left
  vg.filter (out);
  EXPECT_TRUE (out.empty ());
}

TEST (VoxelFilter, SurfacePointCloudHasNoInteriorVoxels)
{
  // A solid ball on a 0.5 mm lattice: boundary voxels are exactly the occupied ones with an empty 6-neighbour.
  pcl::PointCloud<pcl::PointXYZ>::Ptr c (new pcl::PointCloud<pcl::PointXYZ>);
  for (float x = -5; x <= 5; x += 0.25f)
    for (float y = -5; y <= 5; y += 0.25f)
      for (float z = -5; z <= 5; z += 0.25f)
        if (x * x + y * y + z * z <= 16.f)
          c->push_back (pcl::PointXYZ (x, y, z));
  pcl::VoxelGridOccupancy<pcl::PointXYZ> vg;
  vg.setInputCloud (c);
  vg.setLeafSize (0.5);
  pcl::PointCloud<pcl::PointXYZ> vpc, spc;
  vg.filter (vpc);
  vg.setBoundaryOnly (true);
  vg.filter (spc);
  EXPECT_LT (spc.size (), vpc.size () / 2);
  EXPECT_GT (spc.size (), 0u);
  // Every SPC voxel has a 6-neighbour outside the VPC; every VPC voxel without one is absent from the SPC.
  std::set<std::tuple<int, int, int>> full, surface;
  auto key = [] (const pcl::PointXYZ &p) {
    return std::make_tuple (int (std::floor (p.x / 0.5f)), int (std::floor (p.y / 0.5f)), int (std::floor (p.z / 0.5f)));
  };
  for (const auto &p : vpc)
    full.insert (key (p));
  for (const auto &p : spc)
    surface.insert (key (p));
  for (const auto &k : full)
  {
    const auto [i, j, l] = k;
    const bool open = !full.count ({i - 1, j, l}) || !full.count ({i + 1, j, l}) || !full.count ({i, j - 1, l}) ||
                      !full.count ({i, j + 1, l}) || !full.count ({i, j, l - 1}) || !full.count ({i, j, l + 1});
    EXPECT_EQ (open, surface.count (k) == 1);
  }
  const std::string vti = tempPath ("occ.vti"), mha = tempPath ("occ.mha");
  vg.getOccupancy ().write (vti);
  vg.getOccupancy ().write (mha);
  EXPECT_TRUE (exists (vti));
  EXPECT_TRUE (exists (mha));
  EXPECT_THROW (vg.getOccupancy ().write (tempPath ("occ.nii")), std::runtime_error);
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

// ---- simulator and ISO-surface ---------------------------------------------------------------------------------

TEST (Simulator, DeterministicBySeed)
{
  SweepSettings s;
  s.frame_spacing_mm = 2.0;
  s.pixel_spacing_mm = 0.5;
  const auto ph = Phantom::builtIn ("vertebra");
  const auto a = simulateSweep (*ph, s), b = simulateSweep (*ph, s);
  s.seed = 2;
  const auto c = simulateSweep (*ph, s);
  ASSERT_EQ (a.sequence.frames.size (), b.sequence.frames.size ());
  for (std::size_t i = 0; i < a.sequence.frames.size (); ++i)
  {
    EXPECT_EQ (a.sequence.frames[i].pixels, b.sequence.frames[i].pixels);
    EXPECT_EQ (a.sequence.frames[i].transforms.at ("ProbeToTracker"), b.sequence.frames[i].transforms.at ("ProbeToTracker"));
  }
  bool differ = a.sequence.frames.size () != c.sequence.frames.size ();
  for (std::size_t i = 0; !differ && i < a.sequence.frames.size (); ++i)
    differ = a.sequence.frames[i].pixels != c.sequence.frames[i].pixels;
  EXPECT_TRUE (differ);
}

TEST (Simulator, MaskPointsLieInsideThePhantomUpToTheNoise)
{
  for (const std::string &name : Phantom::builtInNames ())
  {
    SweepSettings s;
    s.frame_spacing_mm = 1.5;
    s.pixel_spacing_mm = 0.4;
    s.corruption = SweepCorruption::preset ("none");
    s.corruption.boundary_jitter_mm = 0.3;  // masks still jitter; tracking is exact here
    const auto ph = Phantom::builtIn (name);
    const auto sw = simulateSweep (*ph, s);
    MaskToPointCloud m2p;
    m2p.setImageToProbe (sw.image_to_probe_reported);
    const auto cloud = m2p.compute (sw.sequence);
    ASSERT_GT (cloud->size (), 100u) << name;
    // Jitter has unit variance × amplitude over 6 waves: |offset| ≤ amplitude·6/√3.
    const double bound = 0.3 * 6 / std::sqrt (3.0) + 1e-3;
    for (std::size_t i = 0; i < cloud->size (); i += 7)
    {
      const Eigen::Vector3d p = (*cloud)[i].getVector3fMap ().cast<double> () - s.phantom_offset_mm;
      ASSERT_LT (ph->sdf (p), bound) << name;
    }
  }
  EXPECT_THROW (Phantom::builtIn ("teapot"), std::invalid_argument);
  // A closed mesh file as a phantom: the torus's own surface, inside/outside right, the distance about right.
  const auto torus = Phantom::builtIn ("torus");
  const std::string stl = tempPath ("torus.stl");
  ASSERT_EQ (pcl::io::savePolygonFileSTL (stl, torus->groundTruthMesh (0.5), true), true);
  const auto mesh_phantom = Phantom::fromMeshFile (stl);
  EXPECT_LT (mesh_phantom->sdf (Eigen::Vector3d (14, 0, 0)), -4.0);  // in the tube (R 14, r 5)
  EXPECT_GT (mesh_phantom->sdf (Eigen::Vector3d (0, 0, 0)), 8.0);    // in the hole
  EXPECT_NEAR (mesh_phantom->sdf (Eigen::Vector3d (14, 0, 7)), 2.0, 0.3);
  std::remove (stl.c_str ());
  EXPECT_THROW (Phantom::fromMeshFile ("/nonexistent.stl"), std::runtime_error);
}

namespace
{
/** A closed box mesh (8 corners, 12 outward triangles) centred at the origin. */
pcl::PolygonMesh
boxMesh (const Eigen::Vector3d &half)
{
  pcl::PointCloud<pcl::PointXYZ> v;
  for (int i = 0; i < 8; ++i)
    v.push_back (pcl::PointXYZ (float ((i & 1) ? half.x () : -half.x ()), float ((i & 2) ? half.y () : -half.y ()),
                                float ((i & 4) ? half.z () : -half.z ())));
  pcl::PolygonMesh m;
  pcl::toPCLPointCloud2 (v, m.cloud);
  const int faces[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                            {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto &f : faces)
  {
    pcl::Vertices t;
    t.vertices = {f[0], f[1], f[2]};
    m.polygons.push_back (t);
  }
  return m;
}

/** Distance of p to the surface of the box [-half, half]. */
double
boxSurfaceDistance (const Eigen::Vector3d &p, const Eigen::Vector3d &half)
{
  const Eigen::Vector3d q = p.cwiseAbs () - half;
  return q.maxCoeff () > 0 ? q.cwiseMax (0.0).norm () : -q.maxCoeff ();
}
} // namespace

TEST (MeshPhantom, TheTruthIsTheInputMeshAndThinPlatesSurvive)
{
  // A 1 mm plate 100 x 60 mm: the old phantom sampled the distance on 1.04 mm cells and lost it.
  const Eigen::Vector3d half (50, 30, 0.5);
  const std::string ply = tempPath ("plate.ply");
  ASSERT_EQ (pcl::io::savePolygonFilePLY (ply, boxMesh (half), true), true);
  const auto plate = Phantom::fromMeshFile (ply);
  EXPECT_LT (plate->sdf (Eigen::Vector3d (10, 5, 0.1)), 0);    // inside the plate, 0.4 mm from its face
  EXPECT_NEAR (plate->sdf (Eigen::Vector3d (10, 5, 0.1)), -0.4, 1e-6);
  EXPECT_NEAR (plate->sdf (Eigen::Vector3d (10, 5, 0.9)), 0.4, 1e-6);
  EXPECT_NEAR (plate->sdf (Eigen::Vector3d (51, 31, 0)), std::sqrt (2.0), 1e-6);  // beyond an edge: the edge's normal
  EXPECT_GT (plate->sdf (Eigen::Vector3d (50.3, 30.3, 0.7)), 0);                  // beyond a corner: the vertex's
  SweepSettings s;
  s.pixel_spacing_mm = 0.2;
  s.frame_spacing_mm = 3.0;
  s.corruption = SweepCorruption::preset ("none");
  const auto sw = simulateSweep (*plate, s);
  // The truth file is the input mesh, moved into the tracker frame: every vertex where it was.
  const auto truth = test_shapes::meshVertices (sw.ground_truth);
  ASSERT_EQ (truth.size (), 8u);
  for (const auto &p : truth)
  {
    const Eigen::Vector3d q = p.getVector3fMap ().cast<double> () - s.phantom_offset_mm;
    EXPECT_LT ((q.cwiseAbs () - half).cwiseAbs ().maxCoeff (), 1e-4) << q.transpose ();
  }
  // Every mask boundary pixel lies within one pixel of the plate's surface, and the plate is in every frame over it.
  std::size_t frames_with_plate = 0, boundary = 0;
  double worst = 0;
  for (std::size_t f = 0; f < sw.sequence.frames.size (); ++f)
  {
    const auto &fr = sw.sequence.frames[f];
    const int W = sw.sequence.width, H = sw.sequence.height;
    const Eigen::Matrix4d image_to_phantom = sw.probe_to_tracker_true[f] * sw.image_to_probe_true;
    bool any = false;
    for (int y = 1; y + 1 < H; ++y)
      for (int x = 1; x + 1 < W; ++x)
      {
        if (!fr.pixels[std::size_t (y) * W + x])
          continue;
        any = true;
        const bool edge = !fr.pixels[std::size_t (y) * W + x - 1] || !fr.pixels[std::size_t (y) * W + x + 1] ||
                          !fr.pixels[std::size_t (y - 1) * W + x] || !fr.pixels[std::size_t (y + 1) * W + x];
        if (!edge)
          continue;
        const Eigen::Vector3d p = imageToFrame (image_to_phantom, Eigen::Vector2d (x, y)) - s.phantom_offset_mm;
        worst = std::max (worst, boxSurfaceDistance (p, half));
        ++boundary;
      }
    frames_with_plate += any;
  }
  EXPECT_GT (boundary, 1000u);
  EXPECT_GE (frames_with_plate, sw.sequence.frames.size () * 8 / 10);
  EXPECT_LE (worst, s.pixel_spacing_mm + 1e-6);
  std::remove (ply.c_str ());
}

TEST (MajorityOccupancy, UndoesTheDilationOfTrackingNoise)
{
  // 1 mm / 0.5 deg tracking noise, no holes: the union of the masks is the frames' envelope, dilated by the noise;
  // the majority vote is not. Measured on their ISO-surfaces: the mean signed distance of the vertices from the
  // true sphere (r = 12).
  SweepSettings s;
  s.pixel_spacing_mm = 0.25;
  s.frame_spacing_mm = 0.5;
  s.corruption.dropout_holes_per_frame = 0;
  const auto ph = Phantom::builtIn ("sphere");
  const auto sw = simulateSweep (*ph, s);
  MaskToPointCloud m2p;
  m2p.setImageToProbe (sw.image_to_probe_reported);
  pcl::VoxelGridOccupancy<pcl::PointXYZ> vg;
  vg.setInputCloud (m2p.compute (sw.sequence));
  vg.setLeafSize (0.5);
  vg.setMinimumComponentSize (20);
  pcl::PointCloud<pcl::PointXYZ> vox;
  vg.filter (vox);
  OccupancyVolume majority = majorityVoteOccupancy (sw.sequence, m2p, 0.5);
  majority.removeSmallComponents (1, 20);
  auto bias = [&] (const OccupancyVolume &v) {
    OccupancyIsoSurface iso;
    iso.setHoleFillingRadius (2);
    pcl::PolygonMesh mesh;
    iso.reconstruct (v, mesh);
    const auto pts = test_shapes::meshVertices (mesh);
    double e = 0;
    for (const auto &p : pts)
      e += ((p.getVector3fMap ().cast<double> () - s.phantom_offset_mm).norm () - 12.0) / double (pts.size ());
    return e;
  };
  const double union_bias = bias (vg.getOccupancy ()), majority_bias = bias (majority);
  EXPECT_GT (union_bias, 0.3) << "the union should be dilated by the tracking noise";
  EXPECT_LT (std::fabs (majority_bias), 0.5 * union_bias) << majority_bias << " vs " << union_bias;
  // Every count is a vote: 0 or 1.
  for (auto n : majority.counts)
    ASSERT_LE (n, 1u);
  // No mask pixel anywhere: a clear error.
  TrackedSequence empty = sw.sequence;
  for (auto &f : empty.frames)
    std::fill (f.pixels.begin (), f.pixels.end (), 0);
  EXPECT_THROW (majorityVoteOccupancy (empty, m2p, 0.5), std::invalid_argument);
}

TEST (IsoSurface, SimulatedSphereSweepIsOneGenusZeroSurfaceNearTheTruth)
{
  SweepSettings s;
  s.pixel_spacing_mm = 0.25;
  s.frame_spacing_mm = 0.5;
  s.corruption = SweepCorruption::preset ("mild");
  const auto ph = Phantom::builtIn ("sphere");
  const auto sw = simulateSweep (*ph, s);
  MaskToPointCloud m2p;
  m2p.setImageToProbe (sw.image_to_probe_reported);
  const auto cloud = m2p.compute (sw.sequence);
  pcl::VoxelGridOccupancy<pcl::PointXYZ> vg;
  vg.setInputCloud (cloud);
  vg.setLeafSize (0.5);
  vg.setMinimumCount (2);  // speckle blobs are small
  pcl::PointCloud<pcl::PointXYZ> vox;
  vg.filter (vox);
  OccupancyIsoSurface iso;
  pcl::PolygonMesh mesh;
  iso.reconstruct (vg.getOccupancy (), mesh);
  const auto t = computeMeshTopology (mesh);
  EXPECT_EQ (t.components, 1u) << t.summary ();
  EXPECT_EQ (t.genus, 0);
  EXPECT_TRUE (t.watertight);
  // Mild corruption: 0.3 mm tracking noise, 0.15 mm jitter, 0.5 mm voxels: the mean vertex distance to the
  // true sphere (r = 12) stays under one voxel.
  double mean = 0;
  const auto v = test_shapes::meshVertices (mesh);
  for (const auto &p : v)
    mean += std::fabs ((p.getVector3fMap ().cast<double> () - s.phantom_offset_mm).norm () - 12.0) / v.size ();
  EXPECT_LT (mean, 0.5);
  // The ground-truth mesh is the sphere, in the tracker frame.
  for (const auto &p : test_shapes::meshVertices (sw.ground_truth))
    ASSERT_NEAR ((p.getVector3fMap ().cast<double> () - s.phantom_offset_mm).norm (), 12.0, 0.02);
}
