// sweepDirection: one sweep's frames share a normal, the probe's travel; two views have none.
#include <pcl_neural_sdf/freehand/sweep_direction.h>
#include <pcl_neural_sdf/simulation/sweep_simulator.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace pcl_neural_sdf;

namespace
{
SweepSettings
sphereSweep (double azimuth_deg)
{
  SweepSettings s;
  s.pixel_spacing_mm = 0.5;
  s.azimuth_deg = azimuth_deg;
  return s;
}
} // namespace

TEST (SweepDirection, OneSweepsFramesShareTheTravelDirection)
{
  // The simulator sweeps along the tracker's x, turned by the azimuth about the vertical (z); its frames tilt by a few
  // degrees (hand tilt, 0.5° tracking jitter), so the normals are near parallel, not equal.
  for (const double azimuth : {0.0, 35.0})
  {
    const auto sw = simulateSweep (*Phantom::builtIn ("sphere"), sphereSweep (azimuth));
    MaskToPointCloud mapper;
    mapper.setImageToProbe (sw.image_to_probe_reported);
    const SweepDirection d = sweepDirection (sw.sequence, mapper);
    const double a = azimuth * M_PI / 180;
    EXPECT_EQ (d.frames, sw.sequence.frames.size ());
    EXPECT_GT (d.coherence, 0.98) << "azimuth " << azimuth;
    EXPECT_NEAR (d.direction.norm (), 1.0, 1e-9);
    EXPECT_GT (std::fabs (d.direction.dot (Eigen::Vector3d (std::cos (a), std::sin (a), 0))), 0.99) << "azimuth " << azimuth;
  }
}

TEST (SweepDirection, TwoViewsAtRightAnglesHaveNone)
{
  const auto sw = simulateSweeps (*Phantom::builtIn ("sphere"), {sphereSweep (0), sphereSweep (90)});
  MaskToPointCloud mapper;
  mapper.setImageToProbe (sw.image_to_probe_reported);
  const SweepDirection d = sweepDirection (sw.sequence, mapper);
  EXPECT_LT (d.coherence, 0.7);
  EXPECT_GT (d.coherence, 0.4);
  EXPECT_EQ (d.direction, Eigen::Vector3d::Zero ());
  // Frames without a usable pose are not counted; with fewer than two there is no direction.
  TrackedSequence one = sw.sequence;
  one.frames.resize (1);
  EXPECT_EQ (sweepDirection (one, mapper).direction, Eigen::Vector3d::Zero ());
  for (auto &f : one.frames)
    f.transform_ok["ProbeToTracker"] = false;
  EXPECT_EQ (sweepDirection (one, mapper).frames, 0u);
}
