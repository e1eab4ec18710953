// N-wire calibration: the real fCal 2.0 data (skipped without ../shared), a simulated phantom with a known
// calibration, degenerate input.
#include <pcl_neural_sdf/calibration/calibration_report.h>
#include <pcl_neural_sdf/calibration/nwire_calibration.h>
#include <pcl_neural_sdf/calibration/target_calibration.h>
#include <pcl_neural_sdf/calibration/self_calibration.h>
#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/simulation/sweep_simulator.h>

#include <pcl_neural_sdf/io/tracked_sequence.h>
#include <pcl_neural_sdf/io/plus_config.h>

#include <gtest/gtest.h>

#include <unistd.h>

#include <Eigen/Geometry>

#include <cmath>
#include <fstream>
#include <random>

using namespace pcl_neural_sdf;

namespace
{
const std::string kPlusData = PNS_SHARED_DATA;
const std::string kResults = kPlusData + "/FreehandCalibration3NWires_fCal2.0.results.xml";
const std::string kConfig = kPlusData + "/PlusDeviceSet_fCal_Sim_SpatialCalibration_2.0.xml";

bool
exists (const std::string &p)
{
  return std::ifstream (p).good ();
}

/** The fCal 2.0 phantom's three N patterns (Phantom frame, mm), as in its config. */
std::vector<NWirePattern>
fcalPatterns ()
{
  auto w = [] (const char *n, double x0, double z0, double x1, double z1) {
    return NWire{n, Eigen::Vector3d (x0, 0, z0), Eigen::Vector3d (x1, 40, z1)};
  };
  return {NWirePattern{{w ("7:G1_g1", 30, 20, 30, 20), w ("8:L1_h1", 55, 20, 35, 20), w ("9:M1_m1", 60, 20, 60, 20)}},
          NWirePattern{{w ("4:G3_g3", 30, 10, 30, 10), w ("5:H3_l3", 35, 10, 55, 10), w ("6:M3_m3", 60, 10, 60, 10)}},
          NWirePattern{{w ("1:H5_h5", 35, 0, 35, 0), w ("2:L5_i5", 55, 0, 40, 0), w ("3:M5_m5", 60, 0, 60, 0)}}};
}

double
maxCornerDistance (const Eigen::Matrix4d &a, const Eigen::Matrix4d &b, double w, double h)
{
  double worst = 0;
  for (double u : {0.0, w - 1})
    for (double v : {0.0, h - 1})
      worst = std::max (worst, ((a - b) * Eigen::Vector4d (u, v, 0, 1)).norm ());
  return worst;
}

/** Where every wire crosses the image plane (pixels, plus noise) into f.dots; false when a wire is hit near its end. */
bool
imageDots (const std::vector<NWirePattern> &patterns, const Eigen::Matrix4d &phantom_to_image, std::normal_distribution<double> &n,
           std::mt19937_64 &rng, NWireFrame &f)
{
  bool ok = true;
  for (const auto &p : patterns)
    for (const auto &w : p.wires)
    {
      const Eigen::Vector3d a = (phantom_to_image * w.front.homogeneous ()).head<3> (),
                            b = (phantom_to_image * w.back.homogeneous ()).head<3> ();
      const double t = -a.z () / (b.z () - a.z ());
      ok = ok && t > 0.02 && t < 0.98;
      f.dots.push_back ((a + t * (b - a)).head<2> () + Eigen::Vector2d (n (rng), n (rng)));
    }
  return ok;
}

/** Frames of a simulated N-wire phantom seen through `truth`: the image plane cuts every wire; dots get noise. */
NWireData
simulatedData (const ImageToProbeParameters &truth, int frames, double noise_px, bool rotate, std::uint64_t seed,
               bool one_pattern_sliding = false)
{
  // one_pattern_sliding: a single N, the probe only sliding along the wires — the middle dots then lie on one
  // image line, so the image's vertical direction is not determined.
  NWireData d;
  d.patterns = fcalPatterns ();
  if (one_pattern_sliding)
    d.patterns.resize (1);
  std::mt19937_64 rng (seed);
  std::uniform_real_distribution<double> u (-1, 1);
  std::normal_distribution<double> n (0, noise_px);
  // Nominal Image→Phantom: image x → phantom x, image y (depth) → phantom z, the image normal along −y.
  Eigen::Matrix3d R0;
  R0 << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  const Eigen::Matrix4d image_to_probe = truth.matrix ();
  auto both = [&] (std::vector<NWireFrame> &out, int count) {
    while (int (out.size ()) < count)
    {
      const Eigen::Matrix3d R = rotate ? (Eigen::AngleAxisd (0.25 * u (rng), Eigen::Vector3d::UnitX ()) *
                                          Eigen::AngleAxisd (0.25 * u (rng), Eigen::Vector3d::UnitY ()) *
                                          Eigen::AngleAxisd (0.25 * u (rng), Eigen::Vector3d::UnitZ ()))
                                             .toRotationMatrix () * R0
                                       : R0;
      Eigen::Matrix4d image_to_phantom = Eigen::Matrix4d::Identity ();
      image_to_phantom.block<3, 3> (0, 0) = R * Eigen::Vector3d (0.08, 0.08, 0.08).asDiagonal ();
      image_to_phantom.block<3, 1> (0, 3) = one_pattern_sliding ? Eigen::Vector3d (22, 20 + 10 * u (rng), -6)
                                                                : Eigen::Vector3d (22 + 3 * u (rng), 20 + 10 * u (rng), -6 + 2 * u (rng));
      // The probe pose that realises it: Probe→Tracker = (Image→Phantom)·(Image→Probe)⁻¹ with Reference = Tracker.
      const Eigen::Matrix4d phantom_image_scaled = image_to_phantom;  // defines where the plane is
      NWireFrame f;
      f.reference_to_tracker = Eigen::Matrix4d::Identity ();
      // Probe→Phantom is rigid: Image→Phantom = Probe→Phantom · Image→Probe, with the same pixel scales.
      Eigen::Matrix4d probe_to_phantom = Eigen::Matrix4d::Identity ();
      probe_to_phantom.block<3, 3> (0, 0) = R * truth.matrix ().block<3, 3> (0, 0).colwise ().normalized ().transpose ();
      probe_to_phantom.block<3, 1> (0, 3) =
          phantom_image_scaled.block<3, 1> (0, 3) - probe_to_phantom.block<3, 3> (0, 0) * image_to_probe.block<3, 1> (0, 3);
      f.probe_to_tracker = probe_to_phantom;
      const Eigen::Matrix4d phantom_to_image = (probe_to_phantom * image_to_probe).inverse ();
      if (imageDots (d.patterns, phantom_to_image, n, rng, f))
        out.push_back (f);
    }
  };
  both (d.calibration, frames);
  both (d.validation, frames / 2);
  return d;
}

/** Frames of a probe moving smoothly over the phantom (one frame every 0.08 s): the dots are what the image shows at
  * time t, the recorded pose is the tracker's at t − latency_s (so the pose at timestamp + latency matches the image). */
NWireData
movingProbeData (const ImageToProbeParameters &truth, int frames, double noise_px, double latency_s, std::uint64_t seed)
{
  NWireData d;
  d.patterns = fcalPatterns ();
  std::mt19937_64 rng (seed);
  std::normal_distribution<double> n (0, noise_px);
  Eigen::Matrix3d R0;
  R0 << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  const Eigen::Matrix4d image_to_probe = truth.matrix ();
  const Eigen::Matrix3d probe_axes = truth.matrix ().block<3, 3> (0, 0).colwise ().normalized ().transpose ();
  auto probeToPhantom = [&] (double t) {
    const Eigen::Matrix3d R = (Eigen::AngleAxisd (0.2 * std::sin (1.1 * t), Eigen::Vector3d::UnitX ()) *
                               Eigen::AngleAxisd (0.2 * std::sin (0.9 * t + 1), Eigen::Vector3d::UnitY ()) *
                               Eigen::AngleAxisd (0.15 * std::sin (1.3 * t + 2), Eigen::Vector3d::UnitZ ()))
                                  .toRotationMatrix () * R0;
    const Eigen::Vector3d image_origin (22 + 3 * std::sin (1.2 * t), 20 + 10 * std::sin (1.5 * t), -6 + 2 * std::sin (1.7 * t));
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity ();
    m.block<3, 3> (0, 0) = R * probe_axes;
    m.block<3, 1> (0, 3) = image_origin - m.block<3, 3> (0, 0) * image_to_probe.block<3, 1> (0, 3);
    return m;
  };
  auto fill = [&] (std::vector<NWireFrame> &out, int count, double t0) {
    for (int i = 0; i < count; ++i)
    {
      const double t = t0 + 0.08 * i;
      NWireFrame f;
      f.timestamp = t;
      f.probe_to_tracker = probeToPhantom (t - latency_s);
      const Eigen::Matrix4d phantom_to_image = (probeToPhantom (t) * image_to_probe).inverse ();
      if (imageDots (d.patterns, phantom_to_image, n, rng, f))
        out.push_back (f);
    }
  };
  fill (d.calibration, frames, 0.0);
  fill (d.validation, frames / 2, 100.0);
  return d;
}

/** An ImageToProbe like the fCal data's (mm per pixel ~0.08, the probe's origin near the image's top). */
ImageToProbeParameters
typicalCalibration ()
{
  ImageToProbeParameters truth;
  truth.angle_axis = Eigen::Vector3d (0.1, -0.2, 1.6);
  truth.translation = Eigen::Vector3d (11, 48, -0.4);
  truth.scale = Eigen::Vector2d (0.078, 0.074);
  return truth;
}
} // namespace

TEST (NWireCalibration, MiddleWireBySimilarTriangles)
{
  const NWirePattern p = fcalPatterns ()[0];
  // Dots a, b, c with ‖a−b‖/‖a−c‖ = 0.25: the diagonal's point is a quarter of the 30 mm spacing from wire 1.
  const Eigen::Vector3d m = middleWirePoint (p, {0, 0}, {25, 0}, {100, 0});
  EXPECT_NEAR (m.x (), 30 + 7.5, 1e-12);
  EXPECT_NEAR (m.z (), 20, 1e-12);
  EXPECT_NEAR (m.y (), 40 * (55 - 37.5) / 20, 1e-12);  // along the diagonal 55 → 35 over y 0 → 40
  EXPECT_THROW (middleWirePoint (p, {1, 1}, {2, 2}, {1, 1}), std::invalid_argument);
}

TEST (NWireCalibration, RealFcalDataNoWorseThanPlus)
{
  if (!exists (kResults))
    GTEST_SKIP () << "no ../shared/data/plus";
  const NWireData d = readFcalNWireData (kResults, kConfig);
  EXPECT_EQ (d.patterns.size (), 3u);
  EXPECT_GT (d.calibration.size (), 100u);
  EXPECT_GT (d.validation.size (), 50u);
  EXPECT_NEAR (d.plus_calibration_mean_mm, 0.479116, 1e-9);
  // The similar-triangle rule reproduces PLUS's PositionInProbeFrame of the first calibration frame's first middle
  // wire ("24.8858 7.84206 0.7266") — and PLUS's own measure of its matrix (mean of the best 95 %).
  const NWireFrame &f0 = d.calibration.front ();
  const Eigen::Vector3d w = middleWirePoint (d.patterns[0], f0.dots[0], f0.dots[1], f0.dots[2]);
  const Eigen::Vector3d probe =
      (f0.probe_to_tracker.inverse () * f0.reference_to_tracker * d.phantom_to_reference * w.homogeneous ()).head<3> ();
  EXPECT_LT ((probe - Eigen::Vector3d (24.8858, 7.84206, 0.7266)).norm (), 2e-3);
  const CalibrationErrors plus_cal = nwireErrors (d, d.calibration, d.plus_image_to_probe),
                          plus_val = nwireErrors (d, d.validation, d.plus_image_to_probe);
  EXPECT_NEAR (plus_cal.trimmed_mean_mm, 0.479, 0.005);
  EXPECT_NEAR (plus_val.trimmed_mean_mm, 0.539, 0.005);

  const NWireCalibrationResult r = calibrateNWire (d);
  std::cout << r.selection.reason << "\n";
  for (const auto &c : r.selection.candidates)
    std::cout << "  " << c.model.label () << ": CV " << c.cv_mm << " (mean " << c.cv_mean_mm << ") mm\n";
  std::cout << "calibration " << r.calibration.trimmed_mean_mm << " (all " << r.calibration.mean_mm << ") mm, validation "
            << r.validation.trimmed_mean_mm << " (all " << r.validation.mean_mm << ") mm; PLUS "
            << plus_cal.trimmed_mean_mm << " / " << plus_val.trimmed_mean_mm << "\n" << r.ceres_summary << "\n";
  // Held-out error is what the defaults are chosen by: validation no worse than PLUS; the calibration frames need not
  // be fitted harder than PLUS does (that costs validation error on these data, docs/method.md).
  EXPECT_LE (r.validation.trimmed_mean_mm, d.plus_validation_mean_mm);
  EXPECT_LE (r.calibration.trimmed_mean_mm, 1.01 * d.plus_calibration_mean_mm);
  EXPECT_LT (maxCornerDistance (r.image_to_probe, d.plus_image_to_probe, 820, 616), 1.0);
  ASSERT_EQ (r.parameter_stddev.size (), r.model.shear ? 9u : 8u);
  EXPECT_EQ (r.calibration.wire_names.size (), 9u);
  // The cross-validated choice is never worse than least squares by more than 1 %, and fCal 2.0's two frame sets
  // agree (no warning).
  for (const auto &c : r.selection.candidates)
  {
    if (c.model.robust_scale_mm == 0 && c.model.shear == r.model.shear && c.model.residual == r.model.residual)
    {
      EXPECT_LE (r.cross_validated_mm, 1.01 * c.cv_mm);
    }
  }
  EXPECT_TRUE (r.warnings.empty ()) << r.warnings.front ();
  EXPECT_TRUE (std::isfinite (d.calibration.front ().timestamp));
}

TEST (NWireCalibration, SimulatedPhantomRecoversTheKnownCalibration)
{
  const ImageToProbeParameters truth = typicalCalibration ();
  const NWireData d = simulatedData (truth, 60, 0.5, true, 7);
  const NWireCalibrationResult r = calibrateNWire (d);
  const Eigen::Matrix3d Rt = truth.matrix ().block<3, 3> (0, 0).colwise ().normalized (),
                        Rr = r.image_to_probe.block<3, 3> (0, 0).colwise ().normalized ();
  const double angle_deg = Eigen::AngleAxisd (Rt.transpose () * Rr).angle () * 180 / M_PI;
  std::cout << "rotation error " << angle_deg << " deg, translation " << (r.refined.translation - truth.translation).norm ()
            << " mm, scales " << r.refined.scale.transpose () << "; validation " << r.validation.mean_mm << " mm\n";
  EXPECT_LT (angle_deg, 0.5);
  EXPECT_LT ((r.refined.translation - truth.translation).norm (), 0.5);
  EXPECT_LT ((r.refined.scale.cwiseQuotient (truth.scale) - Eigen::Vector2d::Ones ()).cwiseAbs ().maxCoeff (), 0.01);
  EXPECT_FALSE (r.poorly_conditioned) << r.conditioning_note;
  EXPECT_TRUE (r.outliers.empty ());
}

TEST (CalibrationReport, TheTextAndJsonCarryTheResult)
{
  const ImageToProbeParameters truth = typicalCalibration ();
  const NWireData d = simulatedData (truth, 40, 0.5, true, 3);
  NWireCalibrationOptions o;
  o.outlier_mm = 1.25;
  const NWireCalibrationResult r = calibrateNWire (d, o);
  const std::string text = nwireReportText (r, d, o);
  EXPECT_NE (text.find ("ImageToProbe:\n" + matrixText (r.image_to_probe)), std::string::npos) << text;
  EXPECT_NE (text.find ("N-wire calibration: " + r.model.label ()), std::string::npos) << text;
  EXPECT_NE (text.find ("calibration " + std::string (r.calibration.points < 1000 ? " " : "") +
                        std::to_string (r.calibration.points) + " points"), std::string::npos) << text;
  EXPECT_NE (text.find ("Outliers (3D error > 1.25 mm): " + std::to_string (r.outliers.size ()) + " of " +
                        std::to_string (r.calibration.points)), std::string::npos) << text;
  EXPECT_EQ (text.find ("PLUS's result"), d.plus_calibration_mean_mm >= 0 ? text.find ("PLUS's result") : std::string::npos);
  const std::string json = nwireReportJson (r, d, o).str ();
  EXPECT_NE (json.find ("\"mode\": \"nwire\""), std::string::npos);
  EXPECT_NE (json.find ("\"points\": " + std::to_string (r.calibration.points)), std::string::npos) << json;
  EXPECT_NE (json.find ("\"chosen\": \"" + r.model.label () + "\""), std::string::npos) << json;

  Eigen::Matrix4d m = Eigen::Matrix4d::Identity ();
  m (1, 3) = 2.5;
  const std::string mj = matrixJson (m).str ();
  EXPECT_NE (mj.find ("\"13\": 2.5"), std::string::npos) << mj;
  EXPECT_NE (mj.find ("\"33\": 1"), std::string::npos) << mj;
  EXPECT_EQ (matrixText (m).substr (0, 16), "    1 0 0 0\n    ");

  TargetCalibrationResult t;
  t.image_to_probe = m;
  t.target = Eigen::Vector3d (1, 2, 3);
  t.points = 7;
  t.rms_mm = 0.25;
  const std::string point = targetReportText ("point", t, TargetCalibrationOptions ());
  EXPECT_NE (point.find ("Target (Reference frame): 1.0000 2.0000 3.0000 mm"), std::string::npos) << point;
  EXPECT_NE (point.find ("Residual over 7 points"), std::string::npos) << point;
  EXPECT_NE (targetReportText ("plane", t, TargetCalibrationOptions ()).find ("Wall (Reference frame): normal 1.00000"),
             std::string::npos);
  EXPECT_NE (targetReportJson ("plane", t).str ().find ("\"rms_mm\": 0.25"), std::string::npos);
}

TEST (NWireCalibration, DegenerateInputIsAnErrorOrAWarning)
{
  ImageToProbeParameters truth;
  truth.scale = Eigen::Vector2d (0.08, 0.08);
  NWireData few = simulatedData (truth, 2, 0.3, true, 3);
  EXPECT_THROW (calibrateNWire (few), std::invalid_argument);
  // Without rotation but with all three N patterns the 2D→3D map is still determined (N-wires give 3D points).
  const NWireCalibrationResult r_flat = calibrateNWire (simulatedData (truth, 40, 0.3, false, 4));
  EXPECT_FALSE (r_flat.poorly_conditioned) << r_flat.conditioning_note;
  // One N, the probe only sliding along the wires: the middle dots lie on one image line; with noise the solve
  // goes through, and the covariance says the result cannot be trusted.
  NWireData sliding = simulatedData (truth, 40, 0.3, false, 5, true);
  bool flagged = false;
  try
  {
    const NWireCalibrationResult r = calibrateNWire (sliding);
    flagged = r.poorly_conditioned && !r.conditioning_note.empty ();
  }
  catch (const std::invalid_argument &)
  {
    flagged = true;  // exactly collinear
  }
  EXPECT_TRUE (flagged);
  EXPECT_THROW (readFcalNWireData ("/nonexistent/results.xml", kConfig), std::runtime_error);
}

TEST (NWireCalibration, FoldsAreDealtByFrame)
{
  const std::vector<int> f = frameFolds (103, 5);
  ASSERT_EQ (f.size (), 103u);
  std::vector<int> sizes (5, 0);
  for (std::size_t i = 0; i < f.size (); ++i)
  {
    ASSERT_GE (f[i], 0);
    ASSERT_LT (f[i], 5);
    if (i > 0)
    {
      EXPECT_TRUE (f[i] == f[i - 1] || f[i] == f[i - 1] + 1) << "frame " << i;  // runs of consecutive frames
    }
    ++sizes[f[i]];
  }
  for (int n : sizes)
    EXPECT_TRUE (n == 20 || n == 21) << n;
  EXPECT_THROW (frameFolds (3, 5), std::invalid_argument);
  EXPECT_THROW (frameFolds (30, 1), std::invalid_argument);
  // The calibration's folds are those of its frames: one fold per frame, every fold used, its three N's together.
  const NWireData d = simulatedData (typicalCalibration (), 40, 0.5, true, 11);
  NWireCalibrationOptions o;
  o.residual = NWireResidual::middle_wire;
  const NWireCalibrationResult r = calibrateNWire (d, o);
  EXPECT_EQ (r.selection.frame_fold, frameFolds (d.calibration.size (), o.folds));
  EXPECT_EQ (r.selection.candidates.size (), 2u * o.robust_candidates_mm.size ());  // loss × shear
  EXPECT_TRUE (std::isfinite (r.cross_validated_mm));
  EXPECT_FALSE (r.selection.reason.empty ());
}

namespace
{
/** The least-squares candidate's CV error of the chosen parameterisation and residual. */
double
leastSquaresCv (const NWireCalibrationResult &r)
{
  for (const auto &c : r.selection.candidates)
    if (c.model.robust_scale_mm == 0 && c.model.shear == r.model.shear && c.model.residual == r.model.residual)
      return c.cv_mm;
  return std::nan ("");
}
} // namespace

TEST (NWireCalibration, CrossValidationChoosesARobustLossOnGrossOutliers)
{
  for (std::uint64_t seed : {21, 22, 23})
  {
    NWireData d = simulatedData (typicalCalibration (), 80, 0.5, true, seed);
    // 10 % of the (frame, N) observations: the diagonal wire's dot misplaced by 47 px (a reflection picked instead).
    std::mt19937_64 rng (seed + 100);
    for (auto *set : {&d.calibration, &d.validation})
      for (auto &f : *set)
        for (std::size_t p = 0; p < 3; ++p)
          if (std::uniform_real_distribution<double> (0, 1) (rng) < 0.1)
            f.dots[3 * p + 1] += Eigen::Vector2d (40, 25);
    const NWireCalibrationResult r = calibrateNWire (d);
    std::cout << r.selection.reason << "\n";
    EXPECT_GT (r.model.robust_scale_mm, 0) << r.selection.reason;
    EXPECT_LE (r.cross_validated_mm, leastSquaresCv (r) * 1.01);
    ASSERT_EQ (r.selection.candidates.size (), 16u);  // 4 losses × 2 parameterisations × 2 residuals
  }
}

TEST (NWireCalibration, CrossValidationChoosesLeastSquaresOnGaussianNoise)
{
  NWireCalibrationOptions o;
  o.residual = NWireResidual::middle_wire;
  for (std::uint64_t seed : {31, 32, 33})
  {
    // 6 px noise: 3D errors of ~1 mm, where a Huber scale of 0.5 mm acts and would cost efficiency.
    const NWireData d = simulatedData (typicalCalibration (), 80, 6.0, true, seed);
    const NWireCalibrationResult r = calibrateNWire (d, o);
    std::cout << r.selection.reason << "\n";
    EXPECT_EQ (r.model.robust_scale_mm, 0) << r.selection.reason;
    EXPECT_LE (r.cross_validated_mm, leastSquaresCv (r) * 1.01);
  }
  // Explicit settings override the choice.
  const NWireData d = simulatedData (typicalCalibration (), 80, 6.0, true, 31);
  o.robust_scale_mm = 1.0;
  o.shear = NWireShear::with;
  const NWireCalibrationResult given = calibrateNWire (d, o);
  EXPECT_EQ (given.model.robust_scale_mm, 1.0);
  EXPECT_TRUE (given.model.shear);
  EXPECT_EQ (given.selection.candidates.size (), 1u);
  EXPECT_EQ (given.parameter_stddev.size (), 9u);
  o.folds = 0;
  EXPECT_TRUE (std::isnan (calibrateNWire (d, o).cross_validated_mm));
  o.robust_scale_mm = -1;
  EXPECT_THROW (calibrateNWire (d, o), std::invalid_argument);  // something to choose, no folds
}

TEST (NWireCalibration, WireLineDistanceMatchesHandComputedGeometry)
{
  NWireData d;
  d.patterns = {fcalPatterns ()[0]};  // wires x = 30 | (55 → 35 as y 0 → 40) | x = 60, all at z = 20
  d.phantom_to_reference.block<3, 1> (0, 3) = Eigen::Vector3d (1, 0, 0);
  NWireFrame f;
  f.probe_to_tracker.block<3, 1> (0, 3) = Eigen::Vector3d (0, 5, 0);  // Reference = Tracker
  f.dots.assign (3, Eigen::Vector2d (250, 100));
  Eigen::Matrix4d image_to_probe = Eigen::Matrix4d::Zero ();  // u → x, v → z, 0.1 mm/px
  image_to_probe (0, 0) = 0.1;
  image_to_probe (2, 1) = 0.1;
  image_to_probe (1, 2) = 0.1;
  image_to_probe (3, 3) = 1;
  // The dot lands at (25, 5, 10) in the Reference frame; the wires there are x = 31 | through (56, 0) along
  // (−20, 40) | x = 61, at z = 20.
  const std::vector<double> dist = wireLineDistances (d, f, image_to_probe);
  ASSERT_EQ (dist.size (), 3u);
  EXPECT_NEAR (dist[0], std::sqrt (6.0 * 6.0 + 10.0 * 10.0), 1e-9);
  const double in_plane = std::fabs (-31.0 * 40.0 - 5.0 * -20.0) / std::sqrt (20.0 * 20.0 + 40.0 * 40.0);  // |(25−56, 5) × dir|
  EXPECT_NEAR (dist[1], std::sqrt (in_plane * in_plane + 10.0 * 10.0), 1e-9);
  EXPECT_NEAR (dist[2], std::sqrt (36.0 * 36.0 + 10.0 * 10.0), 1e-9);
  // Noise-free frames through the true calibration lie on their wires; the wire-line fit recovers it.
  const ImageToProbeParameters truth = typicalCalibration ();
  const NWireData clean = simulatedData (truth, 30, 0.0, true, 9);
  for (double x : wireLineDistances (clean, clean.calibration[3], truth.matrix ()))
    EXPECT_LT (x, 1e-9);
  NWireCalibrationOptions o;
  o.residual = NWireResidual::wire_lines;
  o.robust_scale_mm = 0;
  o.shear = NWireShear::without;
  o.folds = 0;
  const NWireCalibrationResult r = calibrateNWire (clean, o);
  EXPECT_LT (imageCornerDistance (r.image_to_probe, truth.matrix (), 640, 480), 1e-4);
  EXPECT_LT (r.calibration.wire_line_mean_mm, 1e-6);
}

TEST (NWireCalibration, ShiftedValidationFramesAreWarned)
{
  NWireData d = simulatedData (typicalCalibration (), 60, 0.5, true, 31);
  NWireCalibrationOptions o;
  o.residual = NWireResidual::middle_wire;
  o.shear = NWireShear::without;
  EXPECT_TRUE (calibrateNWire (d, o).warnings.empty ());
  for (auto &f : d.validation)  // the first N's dots 10 px to the right: the phantom moved between the acquisitions
    for (int k = 0; k < 3; ++k)
      f.dots[k] += Eigen::Vector2d (10, 0);
  const NWireCalibrationResult r = calibrateNWire (d, o);
  for (const auto &w : r.warnings)
    std::cout << "warning: " << w << "\n";
  ASSERT_EQ (r.warnings.size (), 4u);  // the error ratio, then the three wires of the first N
  EXPECT_NE (r.warnings[0].find ("validation error"), std::string::npos);
  EXPECT_NE (r.warnings[0].find ("time"), std::string::npos);
  EXPECT_NE (r.warnings[1].find (d.patterns[0].wires[0].name), std::string::npos);
  EXPECT_NEAR ((r.validation.wire_mean_px[0] - r.calibration.wire_mean_px[0]).x (), 10, 0.5);
}

TEST (NWireCalibration, TemporalOffsetIsRecovered)
{
  const ImageToProbeParameters truth = typicalCalibration ();
  const NWireData d = movingProbeData (truth, 150, 0.5, 0.1, 41);
  ASSERT_GT (d.calibration.size (), 60u);
  NWireCalibrationOptions o;
  o.residual = NWireResidual::middle_wire;
  o.robust_scale_mm = 0;
  o.shear = NWireShear::without;
  const NWireCalibrationResult without = calibrateNWire (d, o);
  o.estimate_time_offset = true;
  const NWireCalibrationResult with = calibrateNWire (d, o);
  std::cout << "latency 0.1 s: estimated " << with.time_offset_s << " s; validation " << without.validation.trimmed_mean_mm
            << " -> " << with.validation.trimmed_mean_mm << " mm\n";
  EXPECT_NEAR (with.time_offset_s, 0.1, 0.01);
  EXPECT_LT (with.validation.trimmed_mean_mm, 0.5 * without.validation.trimmed_mean_mm);
  EXPECT_LT (imageCornerDistance (with.image_to_probe, truth.matrix (), 640, 480), 0.5);
  EXPECT_EQ (with.parameter_stddev.size (), 9u);  // 8 + the offset
  NWireData no_times = d;
  for (auto &f : no_times.calibration)
    f.timestamp = std::nan ("");
  EXPECT_THROW (calibrateNWire (no_times, o), std::invalid_argument);
}

namespace
{
/** A random rotation within `max_angle` (rad) of `base`. */
Eigen::Matrix3d
jitter (const Eigen::Matrix3d &base, double max_angle, std::mt19937_64 &rng)
{
  std::uniform_real_distribution<double> u (-1, 1);
  const Eigen::Vector3d axis = Eigen::Vector3d (u (rng), u (rng), u (rng)).normalized ();
  return Eigen::AngleAxisd (max_angle * u (rng), axis).toRotationMatrix () * base;
}

/** Frames seeing a point target X (Reference frame) or a plane n·x = d, through `truth`, with pixel noise. */
std::vector<TrackedImagePoints>
simulatedTargetFrames (const ImageToProbeParameters &truth, int frames, double noise_px, double max_angle, bool plane,
                       std::uint64_t seed)
{
  std::mt19937_64 rng (seed);
  std::uniform_real_distribution<double> u (0, 1);
  std::normal_distribution<double> n (0, noise_px);
  const Eigen::Vector3d X (10, -20, 150), normal = Eigen::Vector3d (0.1, 0.2, 1).normalized ();
  const double d = normal.dot (X);
  const Eigen::Matrix4d M = truth.matrix ();
  Eigen::Matrix3d nominal;  // image x, y, normal in the Reference frame: looking down at the wall
  nominal << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  std::vector<TrackedImagePoints> out;
  Eigen::Matrix4d ref_to_tracker = Eigen::Matrix4d::Identity ();
  ref_to_tracker.block<3, 3> (0, 0) = Eigen::AngleAxisd (0.3, Eigen::Vector3d (1, 2, 3).normalized ()).toRotationMatrix ();
  ref_to_tracker.block<3, 1> (0, 3) = Eigen::Vector3d (100, 50, -30);
  while (int (out.size ()) < frames)
  {
    const Eigen::Matrix3d R = jitter (nominal, max_angle, rng);
    const Eigen::Vector2d centre (100 + 400 * u (rng), 100 + 300 * u (rng));
    Eigen::Matrix4d image_to_ref = Eigen::Matrix4d::Identity ();
    image_to_ref.block<3, 3> (0, 0) = R * Eigen::Vector3d (truth.scale[0], truth.scale[1], truth.scale.mean ()).asDiagonal ();
    // The centre pixel lands on the target (point) or on the wall (plane, shifted along the wall at random).
    Eigen::Vector3d anchor = X;
    if (plane)
    {
      Eigen::Vector3d shift (20 * u (rng) - 10, 20 * u (rng) - 10, 0);
      anchor += shift - normal.dot (shift) * normal;
    }
    image_to_ref.block<3, 1> (0, 3) = anchor - image_to_ref.block<3, 3> (0, 0) * Eigen::Vector3d (centre.x (), centre.y (), 0);
    TrackedImagePoints f;
    f.reference_to_tracker = ref_to_tracker;
    f.probe_to_tracker = ref_to_tracker * image_to_ref * M.inverse ();  // Probe→Ref = Image→Ref · (Image→Probe)⁻¹
    if (!plane)
      f.pixels.push_back (centre + Eigen::Vector2d (n (rng), n (rng)));
    else
    {
      // The wall's line in the image: a·u + b·v = c.
      const Eigen::Vector3d e0 = image_to_ref.block<3, 1> (0, 0), e1 = image_to_ref.block<3, 1> (0, 1),
                            o = image_to_ref.block<3, 1> (0, 3);
      const double a = normal.dot (e0), b = normal.dot (e1), c = d - normal.dot (o);
      if (std::fabs (b) < 1e-3 * std::fabs (a))
        continue;
      for (double uu = 0; uu <= 600; uu += 50)
      {
        const double vv = (c - a * uu) / b;
        if (vv >= 0 && vv <= 500)
          f.pixels.push_back (Eigen::Vector2d (uu, vv) + Eigen::Vector2d (0, n (rng)));
      }
      if (f.pixels.size () < 4)
        continue;
    }
    out.push_back (f);
  }
  return out;
}

ImageToProbeParameters
probeTruth ()
{
  ImageToProbeParameters t;
  t.angle_axis = Eigen::Vector3d (0.05, -0.1, 0.2);
  t.translation = Eigen::Vector3d (-20, 5, 3);
  t.scale = Eigen::Vector2d (0.1, 0.095);
  return t;
}

void
expectRecovered (const ImageToProbeParameters &truth, const TargetCalibrationResult &r)
{
  const Eigen::Matrix3d Rt = truth.matrix ().block<3, 3> (0, 0).colwise ().normalized (),
                        Rr = r.image_to_probe.block<3, 3> (0, 0).colwise ().normalized ();
  const double angle_deg = Eigen::AngleAxisd (Rt.transpose () * Rr).angle () * 180 / M_PI;
  std::cout << "rotation error " << angle_deg << " deg, translation " << (r.refined.translation - truth.translation).norm ()
            << " mm, scales " << r.refined.scale.transpose () << ", mean residual " << r.mean_mm << " mm\n";
  EXPECT_LT (angle_deg, 0.5);
  EXPECT_LT ((r.refined.translation - truth.translation).norm (), 0.5);
  EXPECT_LT ((r.refined.scale.cwiseQuotient (truth.scale) - Eigen::Vector2d::Ones ()).cwiseAbs ().maxCoeff (), 0.01);
  EXPECT_FALSE (r.poorly_conditioned) << r.conditioning_note;
  EXPECT_EQ (r.parameter_stddev.size (), 11u);
}
} // namespace

TEST (TargetCalibration, PointTargetRecoversTheKnownCalibration)
{
  const ImageToProbeParameters truth = probeTruth ();
  const auto frames = simulatedTargetFrames (truth, 60, 0.5, 0.5, false, 11);
  const TargetCalibrationResult r = calibratePointTarget (frames);
  expectRecovered (truth, r);
  EXPECT_LT ((r.target - Eigen::Vector3d (10, -20, 150)).norm (), 0.5);
}

TEST (TargetCalibration, PlaneRecoversTheKnownCalibrationFromARoughStart)
{
  const ImageToProbeParameters truth = probeTruth ();
  const auto frames = simulatedTargetFrames (truth, 80, 0.5, 0.5, true, 12);
  ImageToProbeParameters start = truth;  // a nominal guess: 3 mm, ~3° and 3 % off
  start.translation += Eigen::Vector3d (3, -2, 1);
  start.angle_axis += Eigen::Vector3d (0.04, -0.03, 0.02);
  start.scale *= 1.03;
  const TargetCalibrationResult r = calibratePlane (frames, start);
  expectRecovered (truth, r);
  EXPECT_NEAR (std::fabs (r.target.dot (Eigen::Vector3d (0.1, 0.2, 1).normalized ())), 1.0, 1e-3);
}

TEST (TargetCalibration, DegenerateInputIsAnErrorOrAWarning)
{
  const ImageToProbeParameters truth = probeTruth ();
  EXPECT_THROW (calibratePointTarget (simulatedTargetFrames (truth, 3, 0.5, 0.5, false, 13)), std::invalid_argument);
  // Poses without rotation: the target position and the calibration's translation trade off.
  bool flagged = false;
  try
  {
    const TargetCalibrationResult r = calibratePointTarget (simulatedTargetFrames (truth, 40, 0.5, 0.0, false, 14));
    flagged = r.poorly_conditioned && !r.conditioning_note.empty ();
  }
  catch (const std::invalid_argument &e)
  {
    flagged = std::string (e.what ()).find ("rotate") != std::string::npos;
  }
  EXPECT_TRUE (flagged);
  // Every frame in one pose: any calibration puts the points on one plane, an exact fit of nothing (rms 0). It was
  // reported as well conditioned (σ = 0 from zero residuals) and its config written; the Jacobian's rank says it.
  auto same_pose = simulatedTargetFrames (truth, 20, 0.0, 0.5, true, 15);
  for (auto &f : same_pose)
  {
    f.probe_to_tracker = same_pose.front ().probe_to_tracker;
    f.reference_to_tracker = same_pose.front ().reference_to_tracker;
  }
  try
  {
    calibratePlane (same_pose, truth);
    ADD_FAILURE () << "a plane calibration from one pose was accepted";
  }
  catch (const std::invalid_argument &e)
  {
    EXPECT_NE (std::string (e.what ()).find ("degenerate"), std::string::npos) << e.what ();
  }
  const std::string csv = ::testing::TempDir () + "pns_points_bad.csv";
  std::ofstream (csv) << "frame,u,v,...\n1,2,3,nan\n";
  EXPECT_THROW (readTrackedImagePointsCsv (csv), std::runtime_error);
  EXPECT_THROW (readTrackedImagePointsCsv ("/nonexistent/points.csv"), std::runtime_error);
}

TEST (TargetCalibration, ToolReadsCsvAndWritesThePlusConfig)
{
  const ImageToProbeParameters truth = probeTruth ();
  const auto frames = simulatedTargetFrames (truth, 40, 0.3, 0.5, false, 21);
  const std::string dir = ::testing::TempDir () + "pns_calib_" + std::to_string (::getpid ());
  const std::string csv = dir + "_points.csv", out = dir + "_ImageToProbe.xml";
  {
    std::ofstream f (csv);
    f << "frame,u,v,ProbeToTracker(16),ReferenceToTracker(16)\n";
    f.precision (17);
    for (std::size_t i = 0; i < frames.size (); ++i)
      for (const auto &px : frames[i].pixels)
      {
        f << i << "," << px.x () << "," << px.y ();
        for (const Eigen::Matrix4d *m : {&frames[i].probe_to_tracker, &frames[i].reference_to_tracker})
          for (int k = 0; k < 16; ++k)
            f << "," << (*m) (k / 4, k % 4);
        f << "\n";
      }
  }
  ASSERT_EQ (readTrackedImagePointsCsv (csv).size (), frames.size ());
  const std::string cmd = std::string (PCL_US_CALIBRATE_TOOL) + " -mode point -points " + csv + " -o " + out + " > /dev/null 2>&1";
  ASSERT_EQ (std::system (cmd.c_str ()), 0);
  const Eigen::Matrix4d m = readConfigTransform (out, "Image", "Probe");
  EXPECT_LT ((m.block<3, 1> (0, 3) - truth.translation).norm (), 0.5);
  const Eigen::Matrix<double, 3, 2> column_error = (m - truth.matrix ()).block<3, 2> (0, 0);
  EXPECT_LT (column_error.norm (), 0.01 * truth.scale.norm ());
  std::remove (csv.c_str ());
  std::remove (out.c_str ());
}

// ---------------------------------------------------------------------------------------------------------------
// Self-consistency refinement against the reconstructed surface.
namespace
{
/** The largest distance between the image corners mapped by two ImageToProbe matrices (mm). */
double
cornerError (const Eigen::Matrix4d &a, const Eigen::Matrix4d &b, int w, int h)
{
  double e = 0;
  for (const Eigen::Vector4d &c : {Eigen::Vector4d (0, 0, 0, 1), Eigen::Vector4d (w, 0, 0, 1), Eigen::Vector4d (0, h, 0, 1),
                                  Eigen::Vector4d (w, h, 0, 1)})
    e = std::max (e, ((a - b) * c).head<3> ().norm ());
  return e;
}

pcl_neural_sdf::SimulatedSweep
multiViewSweep (const std::vector<std::pair<double, double>> &views, double calibration_mm, double calibration_deg,
                double latency_s = 0)
{
  using namespace pcl_neural_sdf;
  std::vector<SweepSettings> ss;
  for (std::size_t k = 0; k < views.size (); ++k)
  {
    SweepSettings s;
    s.pixel_spacing_mm = 0.4;  // coarse images and frames keep the test quick
    s.frame_spacing_mm = 1.0;
    s.corruption = SweepCorruption::preset ("mild");
    s.corruption.calibration_error_mm = calibration_mm;
    s.corruption.calibration_error_deg = calibration_deg;
    s.corruption.tracking_latency_s = latency_s;
    s.azimuth_deg = views[k].first;
    s.roll_deg = views[k].second;
    s.seed = 7 + k;
    ss.push_back (s);
  }
  return simulateSweeps (*Phantom::builtIn ("vertebra"), ss);
}

/** The test sweeps' settings: 0.8 mm voxels (their pixels are 0.4 mm, frames 1 mm apart). */
pcl_neural_sdf::SelfCalibrationOptions
sweepOptions (int rounds, bool time_offset = false)
{
  pcl_neural_sdf::SelfCalibrationOptions o;
  o.voxel_mm = 0.8;
  o.rounds = rounds;
  o.estimate_time_offset = time_offset;
  return o;
}

/** Starts from the calibration the sweep reports. */
pcl_neural_sdf::MaskToPointCloud
reportedCalibration (const pcl_neural_sdf::SimulatedSweep &sw)
{
  pcl_neural_sdf::MaskToPointCloud m;
  m.setImageToProbe (sw.image_to_probe_reported);
  return m;
}
} // namespace

TEST (SelfCalibration, MultiViewSweepReducesCalibrationErrorAndChamferDistance)
{
  using namespace pcl_neural_sdf;
  const SimulatedSweep sw = multiViewSweep ({{0, 30}, {90, -30}, {0, -30}, {90, 30}}, 1.5, 1.5);
  const int w = sw.sequence.width, h = sw.sequence.height;
  const double before = cornerError (sw.image_to_probe_reported, sw.image_to_probe_true, w, h);
  ASSERT_GT (before, 1.0);
  const MaskToPointCloud mapper = reportedCalibration (sw);
  const SelfCalibrationOptions o = sweepOptions (10);  // measured: corner error 5.5 -> 0.92 mm in 10 rounds, 0.40 in 20
  const SelfCalibrationResult r = refineCalibrationBySelfConsistency (sw.sequence, mapper, o);
  const double after = cornerError (r.image_to_probe, sw.image_to_probe_true, w, h);
  EXPECT_FALSE (r.poorly_conditioned) << r.conditioning_note;
  EXPECT_LT (after, 0.5 * before);
  EXPECT_LT (r.residual_after_mm, r.residual_before_mm);
  // The reconstruction with the refined calibration is closer to the truth than the one with the initial.
  SelfCalibrationOptions one_round = o;
  one_round.rounds = 1;
  one_round.icp_iterations = 1;
  one_round.max_ceres_iterations = 0;
  const SelfCalibrationResult initial = refineCalibrationBySelfConsistency (sw.sequence, mapper, one_round);
  SurfaceDistanceOptions d;
  d.samples = 30000;
  d.repeats = 1;
  const double cd_before = compareSurfaces (initial.surface, sw.ground_truth, d).full.cd_l1;
  const double cd_after = compareSurfaces (r.surface, sw.ground_truth, d).full.cd_l1;
  EXPECT_LT (cd_after, cd_before);
  std::printf ("corner error %.3f -> %.3f mm, residual %.3f -> %.3f mm, CD-L1 %.3f -> %.3f mm, %zu rounds, spread %.1f deg\n",
               before, after, r.residual_before_mm, r.residual_after_mm, cd_before, cd_after, r.rounds.size (),
               r.orientation_spread_deg);
}

TEST (SelfCalibration, TheSameSweepGivesTheSameCalibration)
{
  // Deterministic to the bit, whatever the threads (VTK's locator named any of the triangles at an edge; the normal of
  // the fit's tangent plane is now theirs in index order).
  const SimulatedSweep sw = multiViewSweep ({{0, 30}, {90, -30}}, 1.5, 1.5);
  const MaskToPointCloud mapper = reportedCalibration (sw);
  const SelfCalibrationResult a = refineCalibrationBySelfConsistency (sw.sequence, mapper, sweepOptions (3));
  const SelfCalibrationResult b = refineCalibrationBySelfConsistency (sw.sequence, mapper, sweepOptions (3));
  EXPECT_EQ (a.image_to_probe, b.image_to_probe);
  EXPECT_EQ (a.residual_after_mm, b.residual_after_mm);
  ASSERT_EQ (a.rounds.size (), b.rounds.size ());
  for (std::size_t i = 0; i < a.rounds.size (); ++i)
    EXPECT_EQ (a.rounds[i].points, b.rounds[i].points);
}

TEST (SelfCalibration, TemporalOffsetIsRecoveredInsteadOfBentIntoTheCalibration)
{
  // The tracker lags 80 ms (1.6 mm of probe travel at 20 mm/s); the calibration itself is right.
  const SimulatedSweep sw = multiViewSweep ({{0, 30}, {90, -30}, {0, -30}, {90, 30}}, 0.0, 0.0, 0.08);
  const int w = sw.sequence.width, h = sw.sequence.height;
  const MaskToPointCloud mapper = reportedCalibration (sw);
  const SelfCalibrationResult fixed = refineCalibrationBySelfConsistency (sw.sequence, mapper, sweepOptions (10));
  const SelfCalibrationResult r = refineCalibrationBySelfConsistency (sw.sequence, mapper, sweepOptions (10, true));
  EXPECT_NEAR (r.time_offset_s, 0.08, 0.02);
  const double bent = cornerError (fixed.image_to_probe, sw.image_to_probe_true, w, h);
  const double kept = cornerError (r.image_to_probe, sw.image_to_probe_true, w, h);
  EXPECT_LT (kept, 0.5 * bent);  // measured: 0.37 mm against 1.73 mm when the offset is not estimated
  EXPECT_LT (kept, 0.6);
  std::printf ("latency 0.080 s -> estimated %.4f s; corner error %.3f mm (without the offset %.3f mm)\n", r.time_offset_s,
               kept, bent);
}

TEST (SelfCalibration, OneViewIsPoorlyConditionedAndEmptyMasksAreAnError)
{
  using namespace pcl_neural_sdf;
  const SimulatedSweep sw = multiViewSweep ({{0, 0}}, 0.0, 0.0);
  const MaskToPointCloud mapper = reportedCalibration (sw);
  const SelfCalibrationOptions o = sweepOptions (1);
  const SelfCalibrationResult r = refineCalibrationBySelfConsistency (sw.sequence, mapper, o);
  EXPECT_TRUE (r.poorly_conditioned);
  EXPECT_LT (r.orientation_spread_deg, 20.0);
  EXPECT_NE (r.conditioning_note.find ("several directions"), std::string::npos);
  TrackedSequence empty = sw.sequence;
  for (auto &f : empty.frames)
    std::fill (f.pixels.begin (), f.pixels.end (), 0);
  EXPECT_THROW (refineCalibrationBySelfConsistency (empty, mapper, o), std::invalid_argument);
  // Tracking that jumps 10 m every other frame: an error naming the frames, before a grid of metres is built
  // (it took 2.8 GB and minutes).
  TrackedSequence jumps = sw.sequence;
  for (std::size_t i = 1; i < jumps.frames.size (); i += 2)
    jumps.frames[i].transforms["ProbeToTracker"](0, 3) += 10000;
  try
  {
    refineCalibrationBySelfConsistency (jumps, mapper, o);
    ADD_FAILURE () << "a sweep jumping 10 m was fitted";
  }
  catch (const std::invalid_argument &e)
  {
    EXPECT_NE (std::string (e.what ()).find ("continuous sweep"), std::string::npos) << e.what ();
    EXPECT_NE (std::string (e.what ()).find ("frames 0-1"), std::string::npos) << e.what ();
  }
}

TEST (SelfCalibration, ToolWritesTheRefinedConfigAndKeepsOutputsOnBadInput)
{
  const SimulatedSweep sw = multiViewSweep ({{0, 30}, {90, -30}, {0, -30}, {90, 30}}, 1.5, 1.5);
  const std::string dir = ::testing::TempDir () + "pns_selfcal_" + std::to_string (::getpid ());
  const std::string seq = dir + ".igs.mha", cfg = dir + "_config.xml", out = dir + "_refined.xml", json = dir + ".json";
  writeTrackedSequence (seq, sw.sequence, true);
  writeConfig (cfg, {{{"Image", "Probe"}, sw.image_to_probe_reported}});
  const std::string tool = std::string (PCL_US_CALIBRATE_TOOL) + " -mode self ";
  ASSERT_EQ (std::system ((tool + seq + " -config " + cfg + " -voxel 0.8 -rounds 4 -o " + out + " -json " + json +
                           " > /dev/null 2>&1").c_str ()), 0);
  const Eigen::Matrix4d m = readConfigTransform (out, "Image", "Probe");
  const int w = sw.sequence.width, h = sw.sequence.height;
  EXPECT_LT (cornerError (m, sw.image_to_probe_true, w, h), cornerError (sw.image_to_probe_reported, sw.image_to_probe_true, w, h));
  std::ifstream j (json);
  const std::string text ((std::istreambuf_iterator<char> (j)), std::istreambuf_iterator<char> ());
  EXPECT_NE (text.find ("\"mode\": \"self\""), std::string::npos);
  EXPECT_NE (text.find ("\"j_after_mm\""), std::string::npos);
  // A missing sequence: a one-line error naming it, non-zero exit, and the earlier output untouched.
  const std::string err = dir + "_err.txt";
  EXPECT_NE (std::system ((tool + dir + "_missing.igs.mha -config " + cfg + " -o " + out + " 2> " + err).c_str ()), 0);
  std::ifstream e (err);
  std::string line;
  std::getline (e, line);
  EXPECT_NE (line.find ("_missing.igs.mha"), std::string::npos) << line;
  EXPECT_TRUE ((readConfigTransform (out, "Image", "Probe") - m).norm () < 1e-9);
  // Two positional arguments, or none, are a usage error.
  EXPECT_NE (std::system ((tool + " -config " + cfg + " > /dev/null 2>&1").c_str ()), 0);
  for (const auto &f : {seq, cfg, out, json, err})
    std::remove (f.c_str ());
}
