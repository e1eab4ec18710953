// The ISO-surface baseline on a simulated sweep.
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
