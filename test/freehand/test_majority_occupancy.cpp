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
