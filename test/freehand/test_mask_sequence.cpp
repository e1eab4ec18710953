// Which images are masks: binary masks and label maps are read as they are; an intensity (B-mode) image is refused
// unless -labels or -threshold says which pixels are the object.
#include <pcl_neural_sdf/freehand/mask_sequence.h>
#include <pcl_neural_sdf/io/plus_config.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>

using namespace pcl_neural_sdf;

namespace
{
const std::string kPlusData = PNS_SHARED_DATA;

/** A 32 × 24 sequence of 3 frames at 0.2 mm/pixel, 1 mm apart along z; `value (x, y)` gives each pixel. */
template <typename F>
TrackedSequence
sequenceOf (F value)
{
  TrackedSequence s;
  s.width = 32;
  s.height = 24;
  for (int k = 0; k < 3; ++k)
  {
    TrackedFrame f;
    for (int y = 0; y < s.height; ++y)
      for (int x = 0; x < s.width; ++x)
        f.pixels.push_back (std::uint8_t (value (x, y)));
    Eigen::Matrix4d p2t = Eigen::Matrix4d::Identity ();
    p2t (2, 3) = k;
    f.transforms["ProbeToTracker"] = p2t;
    f.transform_ok["ProbeToTracker"] = true;
    Eigen::Matrix4d i2p = Eigen::Matrix4d::Identity ();
    i2p (0, 0) = i2p (1, 1) = i2p (2, 2) = 0.2;
    f.transforms["ImageToProbe"] = i2p;
    f.transform_ok["ImageToProbe"] = true;
    s.frames.push_back (f);
  }
  return s;
}

bool
inDisc (int x, int y)
{
  return (x - 16) * (x - 16) + (y - 12) * (y - 12) <= 36;
}

std::size_t
pointsOf (const TrackedSequence &s, const MaskSequenceOptions &o)
{
  const MaskSequence ms = makeMaskSequence (s, "test.mha", o);
  return ms.mapper.compute (ms.sequence)->size ();
}

std::size_t
discPixels ()
{
  std::size_t n = 0;
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 32; ++x)
      n += inDisc (x, y);
  return n;
}

/** The error makeMaskSequence throws for `s` with `o` (empty: none). */
std::string
errorOf (const TrackedSequence &s, const MaskSequenceOptions &o)
{
  try
  {
    makeMaskSequence (s, "b_mode.mha", o);
  }
  catch (const std::runtime_error &e)
  {
    return e.what ();
  }
  return "";
}
} // namespace

TEST (MaskSequence, BinaryMaskAndZeroTo255MaskAreReadAsTheyAre)
{
  const MaskSequenceOptions o;
  EXPECT_EQ (pointsOf (sequenceOf ([] (int x, int y) { return inDisc (x, y) ? 1 : 0; }), o), 3 * discPixels ());
  EXPECT_EQ (pointsOf (sequenceOf ([] (int x, int y) { return inDisc (x, y) ? 255 : 0; }), o), 3 * discPixels ());
}

TEST (MaskSequence, LabelMapOfAFewLabelsIsAMaskAndLabelsSelectOne)
{
  // Four labels: the disc (2), a band (5), a corner (7), background 0.
  const auto labels = [] (int x, int y) { return inDisc (x, y) ? 2 : y < 3 ? 5 : x < 3 ? 7 : 0; };
  const TrackedSequence s = sequenceOf (labels);
  EXPECT_EQ (countGreyLevels (s), 4);
  MaskSequenceOptions o;
  EXPECT_EQ (pointsOf (s, o), 3 * std::size_t (32 * 24 - (24 - 3) * (32 - 3) + discPixels ()));
  o.labels = {2};
  EXPECT_EQ (pointsOf (s, o), 3 * discPixels ());
}

TEST (MaskSequence, IntensityImageIsRefusedNamingTheFileAndTheGreyLevels)
{
  // A B-mode-like image: every pixel non-zero, a bright disc on a speckled background of 200 levels.
  const auto bmode = [] (int x, int y) { return inDisc (x, y) ? 250 : 1 + (x * 7 + y * 13) % 200; };
  const TrackedSequence s = sequenceOf (bmode);
  EXPECT_GT (countGreyLevels (s), kMaxMaskGreyLevels);
  const std::string what = errorOf (s, MaskSequenceOptions ());
  EXPECT_EQ (what.rfind ("b_mode.mha: ", 0), 0u) << what;
  EXPECT_NE (what.find (std::to_string (countGreyLevels (s)) + " grey levels"), std::string::npos) << what;
  EXPECT_NE (what.find ("-threshold"), std::string::npos) << what;
  EXPECT_NE (what.find ("-labels"), std::string::npos) << what;
  // Told which pixels are the object, it is read: -threshold 240 takes the disc, -labels 250 too.
  MaskSequenceOptions t;
  t.threshold = 240;
  EXPECT_EQ (pointsOf (s, t), 3 * discPixels ());
  MaskSequenceOptions l;
  l.labels = {250};
  EXPECT_EQ (pointsOf (s, l), 3 * discPixels ());
}

TEST (MaskSequence, SoftMaskWithThresholdKeepsThePixelsAtOrAboveIt)
{
  // A soft probability mask: 255 at the disc's centre falling off linearly to 0 at radius 10 pixels.
  const auto soft = [] (int x, int y) {
    const double r = std::hypot (x - 16.0, y - 12.0);
    return int (std::lround (std::max (0.0, 255.0 * (1.0 - r / 10.0))));
  };
  const TrackedSequence s = sequenceOf (soft);
  EXPECT_GT (countGreyLevels (s), kMaxMaskGreyLevels);
  EXPECT_NE (errorOf (s, MaskSequenceOptions ()), "");
  MaskSequenceOptions o;
  o.threshold = 128;  // p >= 0.5: radius <= ~5 pixels
  std::size_t expected = 0;
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 32; ++x)
      expected += soft (x, y) >= 128;
  EXPECT_EQ (pointsOf (s, o), 3 * expected);
  o.threshold = 1;  // any non-zero: radius < 10
  EXPECT_GT (pointsOf (s, o), 3 * expected);
}

TEST (MaskSequence, ThresholdOutOfRangeOrWithLabelsIsAnOptionError)
{
  const TrackedSequence s = sequenceOf ([] (int x, int y) { return inDisc (x, y) ? 1 : 0; });
  MaskSequenceOptions o;
  o.threshold = 256;
  EXPECT_THROW (makeMaskSequence (s, "m.mha", o), std::invalid_argument);
  o.threshold = 3;
  o.labels = {1};
  EXPECT_THROW (makeMaskSequence (s, "m.mha", o), std::invalid_argument);
}

TEST (MaskSequence, RealPlusSpineBModeSequenceIsNotAMask)
{
  const std::string mha = kPlusData + "/SpinePhantomFreehand.igs.mha";
  const std::string cfg = kPlusData + "/PlusDeviceSet_SpinePhantomFreehandReconstructionOnly.xml";
  if (!std::ifstream (mha).good ())
    GTEST_SKIP () << "no ../shared/data/plus";
  MaskSequenceOptions o;
  o.config_file = cfg;
  o.frame = MaskToPointCloud::Frame::Reference;
  try
  {
    loadMaskSequence (mha, o);
    FAIL () << "a B-mode sequence was read as a mask";
  }
  catch (const std::runtime_error &e)
  {
    const std::string what = e.what ();
    EXPECT_EQ (what.rfind (mha + ": the frames hold ", 0), 0u) << what;
  }
  o.threshold = 200;
  o.frame_interval = 5;
  const MaskSequence ms = loadMaskSequence (mha, o);
  MaskToPointCloud::Stats st;
  const auto cloud = ms.mapper.compute (ms.sequence, &st);
  EXPECT_GT (cloud->size (), 0u);
  // The bright pixels are a small part of the images, not nearly all of them as without a threshold.
  EXPECT_LT (double (cloud->size ()), 0.2 * double (st.frames_used) * ms.sequence.width * ms.sequence.height);
}

TEST (MaskSequence, ClipFanAndImplausibleCalibrationsAreErrorsBeforeAnyPoint)
{
  const TrackedSequence s = sequenceOf ([] (int x, int y) { return inDisc (x, y) ? 1 : 0; });
  MaskSequenceOptions o;
  o.clip = {-5, -5, -10, -10};
  EXPECT_THROW (makeMaskSequence (s, "m.mha", o), std::invalid_argument);
  o.clip.clear ();
  o.fan = {std::nan (""), 0, 10, 200, -30, 30};
  EXPECT_THROW (makeMaskSequence (s, "m.mha", o), std::invalid_argument);
  o.fan.clear ();
  // ImageToProbe written the other way round: 5 mm pixels (the inverse of 0.2 mm), an image metres from the probe.
  TrackedSequence inverted = s;
  for (auto &f : inverted.frames)
  {
    Eigen::Matrix4d i2p = Eigen::Matrix4d::Identity ();
    i2p (0, 0) = i2p (1, 1) = i2p (2, 2) = 6.0;
    f.transforms["ImageToProbe"] = i2p;
  }
  EXPECT_NE (errorOf (inverted, o).find ("pixels of 6 x 6 mm"), std::string::npos) << errorOf (inverted, o);
  Eigen::Matrix4d far = Eigen::Matrix4d::Identity ();
  far (0, 0) = far (1, 1) = far (2, 2) = 0.2;
  far (0, 3) = 2000;
  EXPECT_THROW (checkPlausibleCalibration (far, 32, 24, "c.xml"), std::runtime_error);
  far (0, 3) = 20;
  EXPECT_NO_THROW (checkPlausibleCalibration (far, 32, 24, "c.xml"));
}
