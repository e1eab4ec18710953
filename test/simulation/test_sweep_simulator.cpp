// The sweep simulator: determinism, masks inside the phantom.
#include "test_shapes.h"
#include "test_support.h"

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
using namespace test_support;

TEST (Simulator, DeterministicBySeed)
{
  SweepSettings s;
  s.frame_spacing_mm = 2.0;
  s.pixel_spacing_mm = 0.5;
  const auto ph = Phantom::builtIn ("vertebra");
  const auto a = simulateSweep (*ph, s), b = simulateSweep (*ph, s);
  s.seed = 2;
  const auto c = simulateSweep (*ph, s);
  ASSERT_EQ (a.sequence.frames.size (), b.sequence.frames.size ());
  for (std::size_t i = 0; i < a.sequence.frames.size (); ++i)
  {
    EXPECT_EQ (a.sequence.frames[i].pixels, b.sequence.frames[i].pixels);
    EXPECT_EQ (a.sequence.frames[i].transforms.at ("ProbeToTracker"), b.sequence.frames[i].transforms.at ("ProbeToTracker"));
  }
  bool differ = a.sequence.frames.size () != c.sequence.frames.size ();
  for (std::size_t i = 0; !differ && i < a.sequence.frames.size (); ++i)
    differ = a.sequence.frames[i].pixels != c.sequence.frames[i].pixels;
  EXPECT_TRUE (differ);
}

TEST (Simulator, MaskPointsLieInsideThePhantomUpToTheNoise)
{
  for (const std::string &name : Phantom::builtInNames ())
  {
    SweepSettings s;
    s.frame_spacing_mm = 1.5;
    s.pixel_spacing_mm = 0.4;
    s.corruption = SweepCorruption::preset ("none");
    s.corruption.boundary_jitter_mm = 0.3;  // masks still jitter; tracking is exact here
    const auto ph = Phantom::builtIn (name);
    const auto sw = simulateSweep (*ph, s);
    MaskToPointCloud m2p;
    m2p.setImageToProbe (sw.image_to_probe_reported);
    const auto cloud = m2p.compute (sw.sequence);
    ASSERT_GT (cloud->size (), 100u) << name;
    // Jitter has unit variance × amplitude over 6 waves: |offset| ≤ amplitude·6/√3.
    const double bound = 0.3 * 6 / std::sqrt (3.0) + 1e-3;
    for (std::size_t i = 0; i < cloud->size (); i += 7)
    {
      const Eigen::Vector3d p = (*cloud)[i].getVector3fMap ().cast<double> () - s.phantom_offset_mm;
      ASSERT_LT (ph->sdf (p), bound) << name;
    }
  }
  EXPECT_THROW (Phantom::builtIn ("teapot"), std::invalid_argument);
  // A closed mesh file as a phantom: the torus's own surface, inside/outside right, the distance about right.
  const auto torus = Phantom::builtIn ("torus");
  const std::string stl = tempPath ("torus.stl");
  ASSERT_EQ (pcl::io::savePolygonFileSTL (stl, torus->groundTruthMesh (0.5), true), true);
  const auto mesh_phantom = Phantom::fromMeshFile (stl);
  EXPECT_LT (mesh_phantom->sdf (Eigen::Vector3d (14, 0, 0)), -4.0);  // in the tube (R 14, r 5)
  EXPECT_GT (mesh_phantom->sdf (Eigen::Vector3d (0, 0, 0)), 8.0);    // in the hole
  EXPECT_NEAR (mesh_phantom->sdf (Eigen::Vector3d (14, 0, 7)), 2.0, 0.3);
  std::remove (stl.c_str ());
  EXPECT_THROW (Phantom::fromMeshFile ("/nonexistent.stl"), std::runtime_error);
}

TEST (Simulator, MasksCutInBlocksAreThoseOfEveryPixel)
{
  // Blocks far from the surface are decided by one SDF value (where the phantom's SDF is 1-Lipschitz), the others
  // split in four until they are: the same masks as evaluating every pixel, on every built-in (the ellipsoid's approximate SDF takes the per-pixel path) and
  // on a mesh phantom, with the boundary jitter and a tilted view.
  const auto torus = Phantom::builtIn ("torus");
  const std::string stl = tempPath ("torus_blocks.stl");
  ASSERT_EQ (pcl::io::savePolygonFileSTL (stl, torus->groundTruthMesh (0.5), true), true);
  std::vector<std::shared_ptr<Phantom>> phantoms;
  for (const std::string &name : Phantom::builtInNames ())
    phantoms.push_back (Phantom::builtIn (name));
  phantoms.push_back (Phantom::fromMeshFile (stl));
  std::size_t decided_inside = 0;
  for (const auto &ph : phantoms)
  {
    SweepSettings s;
    s.frame_spacing_mm = 2.0;
    s.pixel_spacing_mm = 0.3;
    s.roll_deg = 20;
    s.corruption = SweepCorruption::preset ("none");
    s.corruption.boundary_jitter_mm = 0.3;
    s.mask_block = 1;
    const auto every = simulateSweep (*ph, s);
    for (const int block : {8, 64})  // one level of blocks split to pixels; the default's five levels
    {
      s.mask_block = block;
      const auto blocks = simulateSweep (*ph, s);
      ASSERT_EQ (every.sequence.frames.size (), blocks.sequence.frames.size ()) << ph->name ();
      for (std::size_t i = 0; i < every.sequence.frames.size (); ++i)
        ASSERT_EQ (every.sequence.frames[i].pixels, blocks.sequence.frames[i].pixels)
            << ph->name () << " block " << block << " frame " << i;
    }
    for (const auto &f : every.sequence.frames)
      for (auto v : f.pixels)
        decided_inside += v;
  }
  EXPECT_GT (decided_inside, 100000u);  // the sweeps do cut the phantoms
  std::remove (stl.c_str ());
}
