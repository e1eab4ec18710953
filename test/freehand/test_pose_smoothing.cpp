// smoothTrackedPoses: a tracker's frame-to-frame jitter falls, a smooth motion is kept, invalid poses are left alone.
#include <pcl_neural_sdf/freehand/mask_sequence.h>
#include <pcl_neural_sdf/freehand/pose_smoothing.h>
#include <pcl_neural_sdf/simulation/sweep_simulator.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>

using namespace pcl_neural_sdf;

namespace
{
double
rmsTranslationError (const TrackedSequence &seq, const std::vector<Eigen::Matrix4d> &truth)
{
  double s = 0;
  for (std::size_t i = 0; i < truth.size (); ++i)
    s += (seq.frames[i].transforms.at ("ProbeToTracker").topRightCorner<3, 1> () - truth[i].topRightCorner<3, 1> ())
             .squaredNorm ();
  return std::sqrt (s / double (truth.size ()));
}

/** n frames 0.05 s apart whose ProbeToTracker is a translation position (t) (no rotation). */
template <typename F>
TrackedSequence
translationSequence (int n, F position)
{
  TrackedSequence seq;
  seq.width = seq.height = 1;
  for (int i = 0; i < n; ++i)
  {
    TrackedFrame f;
    f.pixels = {1};
    f.timestamp = 0.05 * i;
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity ();
    m.topRightCorner<3, 1> () = position (f.timestamp);
    f.transforms["ProbeToTracker"] = m;
    f.transform_ok["ProbeToTracker"] = true;
    seq.frames.push_back (f);
  }
  return seq;
}
} // namespace

TEST (PoseSmoothing, ReducesTheSimulatedTrackersJitter)
{
  // The simulator's default corruption: 1 mm / 0.5 deg independent per frame, a hand's tremor and tilt as slow
  // sinusoids, dropped frames (gaps in the timestamps).
  SweepSettings s;
  s.pixel_spacing_mm = 0.5;
  const auto sw = simulateSweep (*Phantom::builtIn ("sphere"), s);
  ASSERT_GT (sw.dropped_frames, 0u);
  TrackedSequence seq = sw.sequence;
  const double before = rmsTranslationError (seq, sw.probe_to_tracker_true);
  const PoseSmoothingStats st = smoothTrackedPoses (seq, "ProbeToTracker", 5);
  const double after = rmsTranslationError (seq, sw.probe_to_tracker_true);
  EXPECT_EQ (st.frames, seq.frames.size ());
  EXPECT_GT (before, 1.4);  // √3 mm expected for 1 mm per axis
  // √(9/40) = 0.47 at the centre of a window of 11; the ends' shorter windows do less.
  EXPECT_LT (after, 0.6 * before) << "before " << before << " after " << after;
  EXPECT_NEAR (st.rms_translation_mm, before, 0.35 * before);
  for (const auto &f : seq.frames)
  {
    const Eigen::Matrix3d r = f.transforms.at ("ProbeToTracker").topLeftCorner<3, 3> ();
    EXPECT_NEAR ((r.transpose () * r - Eigen::Matrix3d::Identity ()).norm (), 0, 1e-9);
    EXPECT_NEAR (r.determinant (), 1, 1e-9);
  }
}

TEST (PoseSmoothing, KeepsAMotionOfConstantAccelerationAndSkipsInvalidPoses)
{
  TrackedSequence seq;
  seq.width = seq.height = 1;
  std::vector<Eigen::Matrix4d> truth;
  for (int i = 0; i < 40; ++i)
  {
    const double t = 0.05 * i;
    TrackedFrame f;
    f.pixels = {1};
    f.timestamp = t;
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity ();
    // Rotation at a constant rate about a fixed axis: a straight line in the rotation vector.
    m.topLeftCorner<3, 3> () = Eigen::AngleAxisd (0.3 * t, Eigen::Vector3d (1, 2, 2).normalized ()).toRotationMatrix ();
    m.topRightCorner<3, 1> () = Eigen::Vector3d (10 + 20 * t + 3 * t * t, -5 * t * t, 7);
    f.transforms["ProbeToTracker"] = m;
    f.transform_ok["ProbeToTracker"] = true;
    truth.push_back (m);
    seq.frames.push_back (f);
  }
  // An invalid pose: neither moved nor used (its matrix is far off, it would pull the neighbours).
  seq.frames[17].transforms["ProbeToTracker"].topRightCorner<3, 1> () += Eigen::Vector3d (500, 0, 0);
  seq.frames[17].transform_ok["ProbeToTracker"] = false;
  const Eigen::Matrix4d invalid = seq.frames[17].transforms["ProbeToTracker"];

  TrackedSequence unchanged = seq;
  EXPECT_EQ (smoothTrackedPoses (unchanged, "ProbeToTracker", 0).frames, 0u);
  for (std::size_t i = 0; i < seq.frames.size (); ++i)
    EXPECT_EQ (unchanged.frames[i].transforms["ProbeToTracker"], seq.frames[i].transforms["ProbeToTracker"]);

  const PoseSmoothingStats st = smoothTrackedPoses (seq, "ProbeToTracker", 4);
  EXPECT_EQ (st.frames, 39u);
  EXPECT_LT (st.max_translation_mm, 1e-9);
  for (std::size_t i = 0; i < seq.frames.size (); ++i)
    if (i != 17)
    {
      EXPECT_LT ((seq.frames[i].transforms["ProbeToTracker"] - truth[i]).norm (), 1e-9) << "frame " << i;
    }
  EXPECT_EQ (seq.frames[17].transforms["ProbeToTracker"], invalid);
}

TEST (PoseSmoothing, CrossValidationPicksAWideWindowForJitterAndNoneForASmoothMotion)
{
  SweepSettings s;
  s.pixel_spacing_mm = 0.5;
  const auto noisy = simulateSweep (*Phantom::builtIn ("sphere"), s);
  s.corruption.tracking_noise_mm = s.corruption.tracking_noise_deg = 0;
  const auto clean = simulateSweep (*Phantom::builtIn ("sphere"), s);
  const PoseSmoothingWindows noisy_w = choosePoseSmoothing (noisy.sequence, "ProbeToTracker");
  const int wide = noisy_w.translation;
  EXPECT_GE (wide, 4);
  EXPECT_GE (noisy_w.rotation, 4);
  const PoseSmoothingWindows clean_w = choosePoseSmoothing (clean.sequence, "ProbeToTracker");
  EXPECT_LT (clean_w.translation, wide);
  EXPECT_LT (clean_w.rotation, noisy_w.rotation);

  // Chosen on the noisy sweep, the window brings the poses nearer the truth than the fixed 5 of the test above does
  // or nearly so (cross-validation minimises the prediction error, not the error to the truth).
  TrackedSequence chosen = noisy.sequence, fixed = noisy.sequence;
  const PoseSmoothingStats st = smoothTrackedPoses (chosen, "ProbeToTracker", -1);
  EXPECT_EQ (st.half_window, wide);
  EXPECT_EQ (st.rotation_half_window, noisy_w.rotation);
  smoothTrackedPoses (fixed, "ProbeToTracker", 5);
  EXPECT_LT (rmsTranslationError (chosen, noisy.probe_to_tracker_true),
             1.1 * rmsTranslationError (fixed, noisy.probe_to_tracker_true));

  // A noiseless motion of constant acceleration: whatever window is chosen (the ends' fits need 3 neighbours to be
  // exact, so it may be a few frames), smoothing with it moves nothing.
  TrackedSequence line =
      translationSequence (30, [] (double t) { return Eigen::Vector3d (2 * t * t, 10 * t, 1); });
  EXPECT_LE (choosePoseSmoothing (line, "ProbeToTracker").translation, 5);
  EXPECT_LE (choosePoseSmoothing (line, "ProbeToTracker").rotation, 5);
  EXPECT_LT (smoothTrackedPoses (line, "ProbeToTracker", -1).max_translation_mm, 1e-9);
}

TEST (PoseSmoothing, TranslationAndRotationGetTheirOwnWindows)
{
  // Jitter in one of them only: that one gets the wide window, the other stays narrow (the hand's motion, the
  // simulator's tremor included, is what its neighbours predict).
  SweepSettings s;
  s.pixel_spacing_mm = 0.5;
  s.corruption.tracking_noise_mm = 0;
  const PoseSmoothingWindows rotation_only =
      choosePoseSmoothing (simulateSweep (*Phantom::builtIn ("sphere"), s).sequence, "ProbeToTracker");
  s.corruption.tracking_noise_mm = 1;
  s.corruption.tracking_noise_deg = 0;
  const PoseSmoothingWindows translation_only =
      choosePoseSmoothing (simulateSweep (*Phantom::builtIn ("sphere"), s).sequence, "ProbeToTracker");
  EXPECT_LT (rotation_only.translation, rotation_only.rotation);
  EXPECT_LT (translation_only.rotation, translation_only.translation);
}

TEST (PoseSmoothing, MaskSequenceSmoothsThePosesEq1UsesAndRefusesANegativeWindow)
{
  SweepSettings s;
  s.pixel_spacing_mm = 0.5;
  const auto sw = simulateSweep (*Phantom::builtIn ("sphere"), s);
  MaskSequenceOptions o;
  o.pose_smoothing = 5;
  TrackedSequence withImageToProbe = sw.sequence;
  for (auto &f : withImageToProbe.frames)
  {
    f.transforms["ImageToProbe"] = sw.image_to_probe_reported;
    f.transform_ok["ImageToProbe"] = true;
  }
  const MaskSequence ms = makeMaskSequence (withImageToProbe, "sweep", o);
  ASSERT_EQ (ms.pose_smoothing.size (), 1u);
  EXPECT_EQ (ms.pose_smoothing[0].first, "ProbeToTracker");
  EXPECT_GT (ms.pose_smoothing[0].second.rms_translation_mm, 0.5);
  EXPECT_LT (rmsTranslationError (ms.sequence, sw.probe_to_tracker_true),
             0.6 * rmsTranslationError (sw.sequence, sw.probe_to_tracker_true));
  EXPECT_NE (describeMaskSequence (ms).find ("ProbeToTracker smoothed"), std::string::npos);

  o.frame = MaskToPointCloud::Frame::Reference;
  EXPECT_EQ (makeMaskSequence (withImageToProbe, "sweep", o).pose_smoothing.size (), 2u);
  o.pose_smoothing = -2;
  EXPECT_THROW (makeMaskSequence (withImageToProbe, "sweep", o), std::invalid_argument);
}

TEST (PoseSmoothing, NeverSmoothsAcrossATrackingJump)
{
  // Two straight sweeps in one file, a metre apart (trackingJumps warns of it): each stays exactly as it was.
  // 10 mm/s, and 1 m further from 0.75 s on.
  TrackedSequence seq = translationSequence (
      30, [] (double t) { return Eigen::Vector3d (10 * t + (t >= 0.7499 ? 1000 : 0), 0, 0); });
  EXPECT_LT (smoothTrackedPoses (seq, "ProbeToTracker", 5).max_translation_mm, 1e-9);
  EXPECT_LT (smoothTrackedPoses (seq, "ProbeToTracker", -1).max_translation_mm, 1e-9);
}

TEST (PoseSmoothing, NeverSmoothsAcrossAPauseBetweenTheSweepsOfAMultiViewSequence)
{
  // Two straight sweeps at constant speed, 30 mm apart and 1 s apart in time (the probe lifted and moved: no
  // tracking jump). Each is kept exactly; a quadratic across the pause would bend both ends.
  TrackedSequence seq = translationSequence (60, [] (double t) {
    return t < 1.5 ? Eigen::Vector3d (10 * t, 0, 0) : Eigen::Vector3d (30, 10 * (t - 1.5), 0);
  });
  for (std::size_t i = 30; i < seq.frames.size (); ++i)
    seq.frames[i].timestamp += 1.0;
  const PoseSmoothingStats st = smoothTrackedPoses (seq, "ProbeToTracker", 10);
  EXPECT_LT (st.max_translation_mm, 1e-9);
  // Simulated: three views of the vertebra, each 1 s after the last; with the pause honoured the chosen windows are
  // a sweep's (with it ignored the rotation window was 1 and the ends moved by up to 5 mm).
  std::vector<SweepSettings> views (3);
  views[1].azimuth_deg = 90;
  views[2].azimuth_deg = 45;
  views[2].roll_deg = 20;
  for (std::size_t k = 0; k < views.size (); ++k)
  {
    views[k].pixel_spacing_mm = 0.5;
    views[k].seed = 1 + k;
  }
  const auto sw = simulateSweeps (*Phantom::builtIn ("vertebra"), views);
  TrackedSequence sim = sw.sequence;
  const double before = rmsTranslationError (sim, sw.probe_to_tracker_true);
  const PoseSmoothingStats s2 = smoothTrackedPoses (sim, "ProbeToTracker", -1);
  EXPECT_GT (s2.rotation_half_window, 1);
  EXPECT_LT (rmsTranslationError (sim, sw.probe_to_tracker_true), 0.6 * before);
}
