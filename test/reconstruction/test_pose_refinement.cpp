#include <pcl_neural_sdf/reconstruction/pose_refinement.h>
#include <pcl_neural_sdf/reconstruction/pose_refinement.h>
#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>
#include <pcl_neural_sdf/reconstruction/freehand_reconstruction.h>
#include <pcl_neural_sdf/simulation/sweep_simulator.h>

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace
{
using namespace pcl_neural_sdf;

/** Views of the vertebra at coarse pixels and frames (a quick test), tracking noise and drift as given. */
SimulatedSweep
trackedSweep (const std::vector<std::pair<double, double>> &views, double noise_mm, double noise_deg, double drift_mm = 0,
              double drift_deg = 0, std::uint64_t seed = 3, const std::string &phantom = "vertebra")
{
  std::vector<SweepSettings> ss;
  for (std::size_t k = 0; k < views.size (); ++k)
  {
    SweepSettings s;
    s.pixel_spacing_mm = 0.4;
    s.frame_spacing_mm = 1.0;
    s.corruption = SweepCorruption::preset ("mild");
    s.corruption.tracking_noise_mm = noise_mm;
    s.corruption.tracking_noise_deg = noise_deg;
    s.corruption.tracking_drift_mm = drift_mm;
    s.corruption.tracking_drift_deg = drift_deg;
    s.azimuth_deg = views[k].first;
    s.roll_deg = views[k].second;
    s.seed = seed + k;
    ss.push_back (s);
  }
  return simulateSweeps (*Phantom::builtIn (phantom), ss);
}

MaskSequence
maskSequence (const SimulatedSweep &sw)
{
  MaskSequenceOptions o;  // the default pose smoothing: the refinement starts where the reconstruction would
  TrackedSequence seq = sw.sequence;
  for (auto &f : seq.frames)
  {
    f.transforms["ImageToProbe"] = sw.image_to_probe_reported;
    f.transform_ok["ImageToProbe"] = true;
  }
  return makeMaskSequence (std::move (seq), "sweep", o);
}

PoseRefinementOptions
coarseOptions ()
{
  PoseRefinementOptions o;
  o.voxel_mm = 0.8;  // the test sweeps' pixels are 0.4 mm, frames 1 mm apart
  return o;
}

double
isoSurfaceError (const MaskSequence &ms, const pcl::PolygonMesh &truth)
{
  FreehandReconstructionOptions o = FreehandReconstructionOptions::preset ("iso");
  o.voxels.voxel_size = 0.8;
  FreehandReconstruction r;
  r.setOptions (o);
  r.setInputSequence (ms);
  pcl::PolygonMesh mesh;
  r.reconstruct (mesh);
  SurfaceDistanceOptions d;
  d.samples = 30000;
  d.repeats = 1;
  return compareSurfaces (mesh, truth, d).full.cd_l1;
}
} // namespace

TEST (PoseRefinement, TheSimulatorWritesTheTruePosesBesideTheTrackedOnes)
{
  const SimulatedSweep sw = trackedSweep ({{0, 0}}, 1.0, 0.5);
  ASSERT_EQ (sw.sequence.frames.size (), sw.probe_to_tracker_true.size ());
  for (std::size_t i = 0; i < sw.sequence.frames.size (); ++i)
  {
    const Eigen::Matrix4d *t = sw.sequence.frames[i].validTransform ("TrueProbeToTracker");
    ASSERT_NE (t, nullptr);
    EXPECT_TRUE (t->isApprox (sw.probe_to_tracker_true[i]));
  }
  const std::string path = "pose_refinement_truth.igs.mha";
  writeTrackedSequence (path, sw.sequence);
  const TrackedSequence back = readTrackedSequence (path);
  ::unlink (path.c_str ());
  ASSERT_EQ (back.frames.size (), sw.sequence.frames.size ());
  EXPECT_TRUE (back.frames[5].validTransform ("TrueProbeToTracker")->isApprox (sw.probe_to_tracker_true[5], 1e-9));
  // The tracked poses are off by the simulator's noise: corners of a 50 mm image, about 1 mm and 0.5 degrees.
  const PoseError e = poseErrorAgainst (sw.sequence, sw.image_to_probe_true);
  EXPECT_EQ (e.frames, sw.sequence.frames.size ());
  EXPECT_GT (e.rms_corner_mm, 1.0);
  EXPECT_LT (e.rms_corner_mm, 3.0);
  EXPECT_LE (e.nonrigid_rms_corner_mm, e.rms_corner_mm);
}

TEST (PoseRefinement, TheDriftModelIsASmoothErrorOverTheSweep)
{
  const SimulatedSweep none = trackedSweep ({{0, 0}}, 0, 0);
  const SimulatedSweep drift = trackedSweep ({{0, 0}}, 0, 0, 1.0, 0.5);
  EXPECT_LT (poseErrorAgainst (none.sequence, none.image_to_probe_true).rms_corner_mm, 1e-9);
  const PoseError e = poseErrorAgainst (drift.sequence, drift.image_to_probe_true);
  EXPECT_GT (e.rms_corner_mm, 0.3);
  // Smooth: consecutive frames' errors differ by a small part of the error (i.i.d. noise would differ by ~√2 of it).
  double step = 0, size = 0;
  const auto &fr = drift.sequence.frames;
  for (std::size_t i = 1; i < fr.size (); ++i)
  {
    const Eigen::Matrix4d ea = *fr[i - 1].validTransform ("ProbeToTracker") * fr[i - 1].validTransform ("TrueProbeToTracker")->inverse ();
    const Eigen::Matrix4d eb = *fr[i].validTransform ("ProbeToTracker") * fr[i].validTransform ("TrueProbeToTracker")->inverse ();
    step += (eb.topRightCorner<3, 1> () - ea.topRightCorner<3, 1> ()).norm ();
    size += eb.topRightCorner<3, 1> ().norm ();
  }
  EXPECT_LT (step, 0.1 * size);
  // Every view of a multi-view sweep meets one field: where two crossing views pass the same place, the position
  // error is nearly the same (the field's slope is at most ~0.35 mm/mm at 1 mm and 60 mm wavelength; independent
  // fields would differ by ~1.4 mm).
  const SimulatedSweep two = trackedSweep ({{0, 0}, {90, 0}}, 0, 0, 1.0, 0);
  const auto &tf = two.sequence.frames;
  double best = 1e9, diff = 0;
  for (std::size_t i = 0; i < tf.size (); ++i)
    for (std::size_t k = i + 1; k < tf.size (); ++k)
    {
      if (std::abs (tf[i].timestamp - tf[k].timestamp) < 0.9)  // the same view
        continue;
      const Eigen::Vector3d ti = tf[i].validTransform ("TrueProbeToTracker")->topRightCorner<3, 1> ();
      const Eigen::Vector3d tk = tf[k].validTransform ("TrueProbeToTracker")->topRightCorner<3, 1> ();
      if ((ti - tk).norm () < best)
      {
        best = (ti - tk).norm ();
        diff = ((tf[i].validTransform ("ProbeToTracker")->topRightCorner<3, 1> () - ti) -
                (tf[k].validTransform ("ProbeToTracker")->topRightCorner<3, 1> () - tk)).norm ();
      }
    }
  ASSERT_LT (best, 3.0);
  EXPECT_LT (diff, 0.35 * best + 0.05) << "closest pair " << best << " mm apart";
}

TEST (PoseRefinement, AMultiViewSweepCorrectsItsTracking)
{
  // Three views, the tracker's jitter and an EM field's distortion (what the refinement is for).
  const SimulatedSweep sw = trackedSweep ({{0, 0}, {90, 0}, {45, 20}}, 1.0, 0.5, 1.0, 0.5);
  MaskSequence ms = maskSequence (sw);
  const PoseError before = poseErrorAgainst (ms.sequence, sw.image_to_probe_reported);
  const double cd_before = isoSurfaceError (ms, sw.ground_truth);
  const PoseRefinementResult r = refineSweepPoses (ms, coarseOptions ());
  ASSERT_TRUE (r.refined) << r.note;
  EXPECT_LT (r.residual_after_mm, r.residual_before_mm);
  EXPECT_EQ (r.frames.size (), ms.sequence.frames.size ());
  applyPoseCorrections (ms, r);
  const PoseError after = poseErrorAgainst (ms.sequence, sw.image_to_probe_reported);
  const double cd_after = isoSurfaceError (ms, sw.ground_truth);
  std::printf ("pose error %.3f -> %.3f mm (non-rigid %.3f -> %.3f), J %.3f -> %.3f mm, CD-L1 %.3f -> %.3f mm, %zu rounds\n",
               before.rms_corner_mm, after.rms_corner_mm, before.nonrigid_rms_corner_mm, after.nonrigid_rms_corner_mm,
               r.residual_before_mm, r.residual_after_mm, cd_before, cd_after, r.rounds.size ());
  // Measured: non-rigid 1.29 -> 0.74 mm (a rigid motion of the whole sequence is beyond any self-consistency).
  EXPECT_LT (after.rms_corner_mm, before.rms_corner_mm);
  EXPECT_LT (after.nonrigid_rms_corner_mm, 0.75 * before.nonrigid_rms_corner_mm);
  EXPECT_LT (cd_after, cd_before);
  // The report carries it.
  const std::string json = poseRefinementJson (r, before, after).str ();
  EXPECT_NE (json.find ("\"pose_error_after\""), std::string::npos);
  EXPECT_NE (poseRefinementSummary (r).find ("rounds"), std::string::npos);
}

TEST (PoseRefinement, APerfectlyTrackedSweepIsLeftAlmostAlone)
{
  const SimulatedSweep sw = trackedSweep ({{0, 0}, {90, 0}}, 0, 0);
  MaskSequence ms = maskSequence (sw);
  const PoseRefinementResult r = refineSweepPoses (ms, coarseOptions ());
  applyPoseCorrections (ms, r);
  const PoseError after = poseErrorAgainst (ms.sequence, sw.image_to_probe_reported);
  std::printf ("refined %d, corners moved %.3f mm RMS, pose error after %.3f mm\n", int (r.refined), r.rms_corner_change_mm,
               after.rms_corner_mm);
  EXPECT_LT (after.rms_corner_mm, 0.25);
}

TEST (PoseRefinement, AFeaturelessOrShortSweepKeepsItsPosesWithANote)
{
  // A half-space: every mask is the lower half of its image, the surface a plane — slides along it cannot be seen.
  TrackedSequence seq;
  seq.width = 60;
  seq.height = 40;
  for (int f = 0; f < 30; ++f)
  {
    TrackedFrame fr;
    fr.pixels.assign (std::size_t (seq.width) * seq.height, 0);
    for (int y = seq.height / 2; y < seq.height; ++y)
      for (int x = 0; x < seq.width; ++x)
        fr.pixels[std::size_t (y) * seq.width + x] = 255;
    Eigen::Matrix4d p = Eigen::Matrix4d::Identity ();
    p (1, 3) = 0.5 * f;
    fr.transforms["ProbeToTracker"] = p;
    fr.transform_ok["ProbeToTracker"] = f != 7;  // an INVALID transform stays skipped
    Eigen::Matrix4d i2p = Eigen::Matrix4d::Identity ();  // columns along x, rows along z (depth): frames 0.5 mm apart in y
    i2p.topLeftCorner<3, 3> () << 0.5, 0, 0, 0, 0, -0.5, 0, 0.5, 0;
    fr.transforms["ImageToProbe"] = i2p;
    fr.transform_ok["ImageToProbe"] = true;
    fr.timestamp = 0.05 * f;
    seq.frames.push_back (fr);
  }
  MaskSequenceOptions mo;
  mo.pose_smoothing = 0;
  MaskSequence ms = makeMaskSequence (seq, "plane", mo);
  const PoseRefinementResult r = refineSweepPoses (ms);
  EXPECT_FALSE (r.refined);
  EXPECT_NE (r.note.find ("featureless"), std::string::npos) << r.note << " observability " << r.observability;
  EXPECT_EQ (r.frames.size (), 29u);
  for (std::size_t k : r.frames)
    EXPECT_NE (k, 7u);
  const MaskSequence before = ms;
  applyPoseCorrections (ms, r);
  for (std::size_t i = 0; i < ms.sequence.frames.size (); ++i)
    EXPECT_TRUE (ms.sequence.frames[i].transforms.at ("ProbeToTracker").isApprox (before.sequence.frames[i].transforms.at ("ProbeToTracker")));

  // Five frames are too few to tell a slow error from the anatomy.
  TrackedSequence shortened = seq;
  shortened.frames.resize (5);
  const PoseRefinementResult s = refineSweepPoses (makeMaskSequence (shortened, "short", mo));
  EXPECT_FALSE (s.refined);
  EXPECT_NE (s.note.find ("too short"), std::string::npos) << s.note;

  // Empty masks and bad options are errors.
  TrackedSequence empty = seq;
  for (auto &f : empty.frames)
    std::fill (f.pixels.begin (), f.pixels.end (), 0);
  EXPECT_THROW (refineSweepPoses (makeMaskSequence (empty, "empty", mo)), std::invalid_argument);
  PoseRefinementOptions bad;
  bad.position_sigma_mm = 0;
  EXPECT_THROW (refineSweepPoses (ms, bad), std::invalid_argument);
}

TEST (PoseRefinement, StoppedBeforeTheFirstRoundItKeepsThePoses)
{
  const SimulatedSweep sw = trackedSweep ({{0, 0}, {90, 0}}, 1.0, 0.5);
  const MaskSequence ms = maskSequence (sw);
  const PoseRefinementResult r = refineSweepPoses (ms, coarseOptions (), [] { return false; });
  EXPECT_TRUE (r.interrupted);
  EXPECT_FALSE (r.refined);
  EXPECT_TRUE (r.rounds.empty ());
}

TEST (PoseRefinement, ABallKeepsItsPosesWithANote)
{
  // Every turn about a ball's centre leaves its surface as it is: three rigid motions unseen. Refined anyway, the
  // sphere's three views got 23 % worse (docs/method.md); they are left as tracked.
  const SimulatedSweep sw = trackedSweep ({{0, 0}, {90, 0}, {45, 20}}, 1.0, 0.5, 0, 0, 3, "sphere");
  const PoseRefinementResult r = refineSweepPoses (maskSequence (sw), coarseOptions ());
  ASSERT_EQ (r.observability_spectrum.size (), 6u);
  EXPECT_FALSE (r.refined);
  EXPECT_LT (r.observability_spectrum[2], 0.06);  // at these coarse pixels even the smallest is below 0.02
  EXPECT_NE (r.note.find ("featureless"), std::string::npos) << r.note << " spectrum " << r.observability_spectrum[0] << " "
                                                       << r.observability_spectrum[1] << " " << r.observability_spectrum[2];
  // The vertebra's three views see every rigid motion.
  const PoseRefinementResult v = refineSweepPoses (maskSequence (trackedSweep ({{0, 0}, {90, 0}, {45, 20}}, 1.0, 0.5)),
                                                   coarseOptions ());
  ASSERT_EQ (v.observability_spectrum.size (), 6u);
  EXPECT_GT (v.observability_spectrum[2], 0.1);
}

TEST (PoseRefinement, TheJointCalibrationRecoversAnImageToProbeErrorOfAPerfectlyTrackedMultiViewSweep)
{
  // A wrong ImageToProbe misplaces each view by its own orientation; with perfect tracking the frames' own priors are
  // tight (the smoothing moved nothing), so only the common correction can make the views agree. The refined
  // calibration D · ImageToProbe moves the image corners closer to the true calibration's, the surface nearer the
  // truth; without refine_calibration the frames cannot.
  std::vector<SweepSettings> ss;
  const std::vector<std::pair<double, double>> views{{0, 0}, {90, 0}, {45, 20}};
  for (std::size_t k = 0; k < views.size (); ++k)
  {
    SweepSettings s;
    s.pixel_spacing_mm = 0.4;
    s.frame_spacing_mm = 1.0;
    s.corruption = SweepCorruption::preset ("mild");
    s.corruption.tracking_noise_mm = s.corruption.tracking_noise_deg = 0;
    s.corruption.calibration_error_mm = 1.5;
    s.corruption.calibration_error_deg = 1.0;
    s.azimuth_deg = views[k].first;
    s.roll_deg = views[k].second;
    s.seed = 3 + k;
    ss.push_back (s);
  }
  const SimulatedSweep sw = simulateSweeps (*Phantom::builtIn ("vertebra"), ss);
  const MaskSequence ms = maskSequence (sw);
  const int w = ms.sequence.width, h = ms.sequence.height;
  auto corner_error = [&] (const Eigen::Matrix4d &i2p) {
    double sum = 0;
    for (const Eigen::Vector2d &c : {Eigen::Vector2d (0, 0), Eigen::Vector2d (w, 0), Eigen::Vector2d (0, h), Eigen::Vector2d (w, h)})
      sum += (imageToFrame (i2p, c) - imageToFrame (sw.image_to_probe_true, c)).squaredNorm ();
    return std::sqrt (sum / 4);
  };
  PoseRefinementOptions o = coarseOptions ();
  o.refine_calibration = true;
  const PoseRefinementResult r = refineSweepPoses (ms, o);
  ASSERT_TRUE (r.refined) << r.note;
  ASSERT_TRUE (r.calibration_refined);
  const double before = corner_error (sw.image_to_probe_reported),
               after = corner_error (r.image_to_probe_correction * sw.image_to_probe_reported);
  EXPECT_LT (after, 0.8 * before) << before << " -> " << after << " mm";  // 3.6 -> 2.6: what all views share is unseen
  MaskSequence joint = ms;
  applyPoseCorrections (joint, r);
  MaskSequence frames_only = ms;
  o.refine_calibration = false;
  const PoseRefinementResult f = refineSweepPoses (ms, o);
  EXPECT_FALSE (f.calibration_refined);
  EXPECT_TRUE (f.image_to_probe_correction.isIdentity ());
  applyPoseCorrections (frames_only, f);
  const double e_joint = isoSurfaceError (joint, sw.ground_truth), e_frames = isoSurfaceError (frames_only, sw.ground_truth),
               e_input = isoSurfaceError (ms, sw.ground_truth);
  EXPECT_LT (e_joint, 0.7 * e_input) << e_input << " -> " << e_joint;
  EXPECT_LT (e_joint, 0.8 * e_frames) << "frames only " << e_frames << ", joint " << e_joint;
}
