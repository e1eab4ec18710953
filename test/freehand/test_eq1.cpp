// Eq. 1: pixels → 3D with the calibration and each frame's pose.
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
