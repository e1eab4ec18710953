// The majority vote of tracked masks.
#include "test_shapes.h"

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

#include <omp.h>

#include <pcl/conversions.h>
#include <pcl/io/vtk_lib_io.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <tuple>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

using namespace pcl_neural_sdf;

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

namespace
{
/** A torus swept at the simulator's defaults but 1 mm between frames. */
const SimulatedSweep &
torusSweep ()
{
  static const SimulatedSweep sw = [] {
    SweepSettings s;
    s.frame_spacing_mm = 1.0;
    return simulateSweep (*Phantom::builtIn ("torus"), s);
  }();
  return sw;
}
} // namespace

TEST (MajorityOccupancy, RunsAlongTheRowsVoteAsEveryMaskPixelListed)
{
  // The pipeline votes from each frame's selected pixels as row runs (no Eq. 1 cloud held); the same counts as the
  // frames' pixel lists, and the runs map to compute ()'s points in its order. A torus sweep, labels and a clip.
  const SimulatedSweep &sw = torusSweep ();
  MaskToPointCloud mapper;
  mapper.setImageToProbe (sw.image_to_probe_reported);
  mapper.setFrameInterval (2);
  mapper.setClipRectangle (10, 0, sw.sequence.width - 30, sw.sequence.height);
  const MaskToPointCloud::SequenceRuns runs = mapper.runs (sw.sequence);
  const auto cloud = mapper.compute (sw.sequence);
  ASSERT_EQ (runs.stats.points, cloud->size ());
  ASSERT_GT (cloud->size (), 10000u);
  std::size_t i = 0;
  bool same = true;
  runs.forEachPoint ([&] (const float *p) { same = same && p[0] == (*cloud)[i].x && p[1] == (*cloud)[i].y && p[2] == (*cloud)[i].z; ++i; });
  EXPECT_TRUE (same);
  std::vector<Eigen::Matrix4d> mats;
  std::vector<std::vector<Eigen::Vector2d>> pixels;
  std::vector<Eigen::Vector4i> regions;
  for (const auto &f : runs.frames)
  {
    const auto sel = mapper.selectedPixels (sw.sequence.frames[f.frame], sw.sequence.width, sw.sequence.height);
    std::vector<Eigen::Vector2d> px;
    for (int y = 0; y < sw.sequence.height; ++y)
      for (int x = 0; x < sw.sequence.width; ++x)
        if (sel[std::size_t (y) * sw.sequence.width + x])
          px.emplace_back (x, y);
    if (px.empty ())
      continue;
    regions.push_back (voteRegion (px, sw.sequence.width, sw.sequence.height, sw.image_to_probe_reported, 3.0));
    mats.push_back (f.image_to_output);
    pixels.push_back (std::move (px));
  }
  const OccupancyVolume listed = majorityVoteOccupancy (mats, pixels, regions, 0.5),
                        from_runs = majorityVoteOccupancy (sw.sequence, mapper, 0.5);
  ASSERT_EQ (listed.dims, from_runs.dims);
  EXPECT_EQ (listed.first_index, from_runs.first_index);
  EXPECT_EQ (listed.counts, from_runs.counts);
  EXPECT_GT (std::count (from_runs.counts.begin (), from_runs.counts.end (), 1u), 1000);
  // The frames vote on all cores: the same counts on one thread.
  const int threads = omp_get_max_threads ();
  omp_set_num_threads (1);
  const OccupancyVolume serial = majorityVoteOccupancy (sw.sequence, mapper, 0.5);
  omp_set_num_threads (threads);
  EXPECT_EQ (serial.counts, from_runs.counts);
}

TEST (MajorityOccupancy, TheRunsSpreadIsThatOfEveryPoint)
{
  // The sweep's spread is taken from the sampled points and each run's ends (an affine map along a row is monotone
  // in every coordinate): the same box, core, far and non-finite counts as measuring every point, the principal
  // extents within float rounding. One frame cut to a run moved 10 km away (far), one to a run with a NaN matrix.
  const SimulatedSweep &sw = torusSweep ();
  MaskToPointCloud mapper;
  mapper.setImageToProbe (sw.image_to_probe_reported);
  MaskToPointCloud::SequenceRuns runs = mapper.runs (sw.sequence);
  ASSERT_GT (runs.frames.size (), 10u);
  const auto keepOneRun = [&] (std::size_t k) {
    for (std::size_t j = k; j < runs.frames.size (); ++j)
      if (!runs.frames[j].runs.empty ())
      {
        runs.frames[j].runs.resize (1);
        return j;
      }
    return runs.frames.size ();
  };
  const std::size_t far = keepOneRun (3), nan = keepOneRun (far + 2);
  ASSERT_LT (nan, runs.frames.size ());
  runs.frames[far].image_to_output (0, 3) += 1e7;
  runs.frames[nan].image_to_output (1, 1) = std::numeric_limits<double>::quiet_NaN ();
  runs.stats.points = 0;
  for (const auto &f : runs.frames)
    for (const auto &r : f.runs)
      runs.stats.points += std::size_t (r.x1 - r.x0 + 1);
  for (const bool odd : {false, true})
  {
    SCOPED_TRACE (odd ? "with the far and NaN runs" : "the sweep alone");
    MaskToPointCloud::SequenceRuns r = runs;
    if (!odd)
    {
      r.frames[far].runs.clear ();
      r.frames[nan].runs.clear ();
      r.stats.points -= std::size_t (runs.frames[far].runs[0].x1 - runs.frames[far].runs[0].x0 + 1) +
                        std::size_t (runs.frames[nan].runs[0].x1 - runs.frames[nan].runs[0].x0 + 1);
    }
    const PointSpread every = measurePointSpread (r.stats.points, [&] (const std::function<void (const float *)> &fn) { r.forEachPoint (fn); });
    const PointSpread ends = r.spread ();
    EXPECT_EQ (ends.points, every.points);
    EXPECT_EQ (ends.box_min, every.box_min);
    EXPECT_EQ (ends.box_max, every.box_max);
    EXPECT_EQ (ends.core_min, every.core_min);
    EXPECT_EQ (ends.core_max, every.core_max);
    EXPECT_EQ (ends.far_points, every.far_points);
    EXPECT_EQ (ends.non_finite, every.non_finite);
    EXPECT_EQ (ends.rounding, every.rounding);
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR (ends.principal_extent[a], every.principal_extent[a], 1e-6 * every.principal_extent[0]);
    EXPECT_EQ (every.far_points, odd ? std::size_t (runs.frames[far].runs[0].x1 - runs.frames[far].runs[0].x0 + 1) : 0u);
    EXPECT_EQ (every.non_finite > 0, odd);
  }
}
