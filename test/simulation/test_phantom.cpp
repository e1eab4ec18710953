// Mesh phantoms: the truth is the input mesh; thin plates survive.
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
#include <limits>
#include <random>
#include <cstdio>
#include <fstream>
#include <set>
#include <tuple>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

using namespace pcl_neural_sdf;
using namespace test_support;

namespace
{
/** A closed box mesh (8 corners, 12 outward triangles) centred at the origin. */
pcl::PolygonMesh
boxMesh (const Eigen::Vector3d &half)
{
  pcl::PointCloud<pcl::PointXYZ> v;
  for (int i = 0; i < 8; ++i)
    v.push_back (pcl::PointXYZ (float ((i & 1) ? half.x () : -half.x ()), float ((i & 2) ? half.y () : -half.y ()),
                                float ((i & 4) ? half.z () : -half.z ())));
  pcl::PolygonMesh m;
  pcl::toPCLPointCloud2 (v, m.cloud);
  const int faces[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                            {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto &f : faces)
  {
    pcl::Vertices t;
    t.vertices = {f[0], f[1], f[2]};
    m.polygons.push_back (t);
  }
  return m;
}

/** Distance of p to the surface of the box [-half, half]. */
double
boxSurfaceDistance (const Eigen::Vector3d &p, const Eigen::Vector3d &half)
{
  const Eigen::Vector3d q = p.cwiseAbs () - half;
  return q.maxCoeff () > 0 ? q.cwiseMax (0.0).norm () : -q.maxCoeff ();
}
} // namespace

TEST (MeshPhantom, TheTruthIsTheInputMeshAndThinPlatesSurvive)
{
  // A 1 mm plate 100 x 60 mm: the old phantom sampled the distance on 1.04 mm cells and lost it.
  const Eigen::Vector3d half (50, 30, 0.5);
  const std::string ply = tempPath ("plate.ply");
  ASSERT_EQ (pcl::io::savePolygonFilePLY (ply, boxMesh (half), true), true);
  const auto plate = Phantom::fromMeshFile (ply);
  EXPECT_LT (plate->sdf (Eigen::Vector3d (10, 5, 0.1)), 0);    // inside the plate, 0.4 mm from its face
  EXPECT_NEAR (plate->sdf (Eigen::Vector3d (10, 5, 0.1)), -0.4, 1e-6);
  EXPECT_NEAR (plate->sdf (Eigen::Vector3d (10, 5, 0.9)), 0.4, 1e-6);
  EXPECT_NEAR (plate->sdf (Eigen::Vector3d (51, 31, 0)), std::sqrt (2.0), 1e-6);  // beyond an edge: the edge's normal
  EXPECT_GT (plate->sdf (Eigen::Vector3d (50.3, 30.3, 0.7)), 0);                  // beyond a corner: the vertex's
  SweepSettings s;
  s.pixel_spacing_mm = 0.2;
  s.frame_spacing_mm = 3.0;
  s.corruption = SweepCorruption::preset ("none");
  const auto sw = simulateSweep (*plate, s);
  // The truth file is the input mesh, moved into the tracker frame: every vertex where it was.
  const auto truth = test_shapes::meshVertices (sw.ground_truth);
  ASSERT_EQ (truth.size (), 8u);
  for (const auto &p : truth)
  {
    const Eigen::Vector3d q = p.getVector3fMap ().cast<double> () - s.phantom_offset_mm;
    EXPECT_LT ((q.cwiseAbs () - half).cwiseAbs ().maxCoeff (), 1e-4) << q.transpose ();
  }
  // Every mask boundary pixel lies within one pixel of the plate's surface, and the plate is in every frame over it.
  std::size_t frames_with_plate = 0, boundary = 0;
  double worst = 0;
  for (std::size_t f = 0; f < sw.sequence.frames.size (); ++f)
  {
    const auto &fr = sw.sequence.frames[f];
    const int W = sw.sequence.width, H = sw.sequence.height;
    const Eigen::Matrix4d image_to_phantom = sw.probe_to_tracker_true[f] * sw.image_to_probe_true;
    bool any = false;
    for (int y = 1; y + 1 < H; ++y)
      for (int x = 1; x + 1 < W; ++x)
      {
        if (!fr.pixels[std::size_t (y) * W + x])
          continue;
        any = true;
        const bool edge = !fr.pixels[std::size_t (y) * W + x - 1] || !fr.pixels[std::size_t (y) * W + x + 1] ||
                          !fr.pixels[std::size_t (y - 1) * W + x] || !fr.pixels[std::size_t (y + 1) * W + x];
        if (!edge)
          continue;
        const Eigen::Vector3d p = imageToFrame (image_to_phantom, Eigen::Vector2d (x, y)) - s.phantom_offset_mm;
        worst = std::max (worst, boxSurfaceDistance (p, half));
        ++boundary;
      }
    frames_with_plate += any;
  }
  EXPECT_GT (boundary, 1000u);
  EXPECT_GE (frames_with_plate, sw.sequence.frames.size () * 8 / 10);
  EXPECT_LE (worst, s.pixel_spacing_mm + 1e-6);
  std::remove (ply.c_str ());
}

TEST (Phantom, EveryBuiltInLiesInItsBoxAsOneClosedPieceOfItsGenus)
{
  for (const std::string &name : Phantom::builtInNames ())
  {
    const auto ph = Phantom::builtIn (name);
    const Eigen::Vector3d lo = ph->boxMin (), hi = ph->boxMax ();
    // Outside on every face of the box (so the simulator's images and the truth mesh hold the whole object)…
    const int n = 40;
    double lowest = std::numeric_limits<double>::infinity ();
    for (int a = 0; a < 3; ++a)
      for (int side = 0; side < 2; ++side)
        for (int i = 0; i <= n; ++i)
          for (int j = 0; j <= n; ++j)
          {
            Eigen::Vector3d p;
            p[a] = side ? hi[a] : lo[a];
            p[(a + 1) % 3] = lo[(a + 1) % 3] + (hi[(a + 1) % 3] - lo[(a + 1) % 3]) * i / n;
            p[(a + 2) % 3] = lo[(a + 2) % 3] + (hi[(a + 2) % 3] - lo[(a + 2) % 3]) * j / n;
            lowest = std::min (lowest, ph->sdf (p));
          }
    EXPECT_GE (lowest, -1e-9) << name << ": the object leaves its box";
    // …and not a loose box (each face within 2.5 mm of the object; the first six's boxes are as they were).
    const auto truth = ph->groundTruthMesh (0.5);
    const auto verts = test_shapes::meshVertices (truth);
    Eigen::Vector3d mlo = Eigen::Vector3d::Constant (1e9), mhi = -mlo;
    for (const auto &v : verts)
    {
      mlo = mlo.cwiseMin (v.getVector3fMap ().cast<double> ());
      mhi = mhi.cwiseMax (v.getVector3fMap ().cast<double> ());
    }
    EXPECT_LT ((mlo - lo).maxCoeff (), 2.5) << name << ": box min " << lo.transpose () << ", surface from " << mlo.transpose ();
    EXPECT_LT ((hi - mhi).maxCoeff (), 2.5) << name << ": box max " << hi.transpose () << ", surface to " << mhi.transpose ();
    const MeshTopology t = computeMeshTopology (truth);
    EXPECT_EQ (t.components, 1u) << name;
    EXPECT_EQ (t.genus, ph->expectedGenus ()) << name;
    EXPECT_TRUE (t.watertight) << name;
  }
}

TEST (Phantom, TheLargeAndThinOnesAreLargeAndThin)
{
  // Issue 15 item 2: >= 120 mm, and a curved plate <= 2 mm thick; item 5: a genus-3 shape with 3 mm arches.
  for (const std::string name : {"sacrum", "scapula"})
  {
    const auto ph = Phantom::builtIn (name);
    EXPECT_GE ((ph->boxMax () - ph->boxMin ()).maxCoeff (), 120.0) << name;
  }
  const auto scapula = Phantom::builtIn ("scapula");
  // Across the blade at (20, -10), where it is bent by 0.4 mm: inside within 1 mm of its mid-surface, outside beyond.
  const double mid = -0.004 * 10 * 10;
  EXPECT_LT (scapula->sdf (Eigen::Vector3d (20, -10, mid + 0.9)), 0);
  EXPECT_LT (scapula->sdf (Eigen::Vector3d (20, -10, mid - 0.9)), 0);
  EXPECT_GT (scapula->sdf (Eigen::Vector3d (20, -10, mid + 1.1)), 0);
  EXPECT_GT (scapula->sdf (Eigen::Vector3d (20, -10, mid - 1.1)), 0);
  const auto atlas = Phantom::builtIn ("atlas");
  // The posterior arch (towards the probe, radius 15 mm): its wall 3 mm from z 13.5 to 16.5 over the canal.
  EXPECT_GT (atlas->sdf (Eigen::Vector3d (0, 0, 13.2)), 0);
  EXPECT_LT (atlas->sdf (Eigen::Vector3d (0, 0, 13.8)), 0);
  EXPECT_LT (atlas->sdf (Eigen::Vector3d (0, 0, -16.2)), 0);
  EXPECT_GT (atlas->sdf (Eigen::Vector3d (0, 0, -16.8)), 0);
  // The new ones' distances (bent, tapered, max-combined) are divided down to stay 1-Lipschitz, so a conservative
  // bound: |sdf(p) - sdf(q)| <= |p - q| on random pairs. (Not the ellipsoid's: Quilez's approximation is not a bound.)
  std::mt19937 rng (3);
  for (const std::string name : {"atlas", "sacrum", "scapula"})
  {
    const auto ph = Phantom::builtIn (name);
    std::uniform_real_distribution<double> u (0, 1);
    for (int i = 0; i < 20000; ++i)
    {
      Eigen::Vector3d p, q;
      for (int a = 0; a < 3; ++a)
      {
        p[a] = ph->boxMin ()[a] - 5 + (ph->boxMax ()[a] - ph->boxMin ()[a] + 10) * u (rng);
        q[a] = p[a] + 2 * (u (rng) - 0.5);
      }
      ASSERT_LE (std::fabs (ph->sdf (p) - ph->sdf (q)), (p - q).norm () * (1 + 1e-9)) << name;
    }
  }
}
