// IoU / Dice of a mesh's cross-sections against masks.
#include "test_shapes.h"
#include "test_support.h"

#include <pcl_neural_sdf/evaluation/contour_overlap.h>
#include <pcl_neural_sdf/evaluation/gaussian_curvature.h>
#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/meshing/sdf_mesher.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <functional>

using namespace pcl_neural_sdf;
using namespace test_support;

TEST (EvaluationOverlap, CircleAgainstAShiftedCircle)
{
  // A long closed cylinder along z (radius 20 px-units), cut by the image plane z = 0; the mask is the same circle
  // shifted by d = 10 pixels. Lens area of two circles: 2R²acos(d/2R) − (d/2)√(4R² − d²).
  const double R = 20.0, d = 10.0;
  const auto cyl = meshOf ([R] (const Eigen::Vector3d &p) { return std::max (std::hypot (p.x (), p.y ()) - R, std::fabs (p.z ()) - 30.0); }, 35.0, 140);
  TrackedSequence seq;
  seq.width = 100;
  seq.height = 80;
  TrackedFrame f;
  f.pixels.assign (std::size_t (seq.width) * seq.height, 0);
  // Image pixel (x, y) ↦ mesh (x − 50, y − 40, 0): the circle centre at pixel (50, 40).
  Eigen::Matrix4d p2t = Eigen::Matrix4d::Identity ();
  p2t.topRightCorner<3, 1> () = Eigen::Vector3d (-50, -40, 0);
  f.transforms["ProbeToTracker"] = p2t;
  for (int y = 0; y < seq.height; ++y)
    for (int x = 0; x < seq.width; ++x)
      if (std::hypot (x - 50 - d, y - 40) < R)
        f.pixels[std::size_t (y) * seq.width + x] = 1;
  seq.frames.push_back (f);
  MaskToPointCloud m;  // ImageToProbe = identity: 1 pixel = 1 unit
  const auto r = contourOverlap (cyl, seq, m);
  ASSERT_EQ (r.frames.size (), 1u);
  const double area = M_PI * R * R, lens = 2 * R * R * std::acos (d / (2 * R)) - (d / 2) * std::sqrt (4 * R * R - d * d);
  EXPECT_NEAR (r.iou, lens / (2 * area - lens), 0.02);
  EXPECT_NEAR (r.dice, lens / area, 0.02);
  EXPECT_NEAR (double (r.frames[0].mesh_pixels), area, 0.02 * area);
  // The same circle: IoU = Dice ≈ 1.
  for (int y = 0; y < seq.height; ++y)
    for (int x = 0; x < seq.width; ++x)
      seq.frames[0].pixels[std::size_t (y) * seq.width + x] = std::hypot (x - 50, y - 40) < R;
  const auto same = contourOverlap (cyl, seq, m);
  EXPECT_GT (same.iou, 0.97);
}
