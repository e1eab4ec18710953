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
#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/mesh/triangle_mesh.h>
#include <pcl_neural_sdf/mesh/winding_number.h>
#include <pcl_neural_sdf/simulation/sweep_simulator.h>

#include <gtest/gtest.h>

#include <pcl/conversions.h>
#include <pcl/io/vtk_lib_io.h>
#include <Eigen/Geometry>

#include <vtkPolyData.h>
#include <vtkQuadricDecimation.h>
#include <vtkSmartPointer.h>
#include <vtkTriangleFilter.h>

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
/** A regular-ish tetrahedron with 20 mm edges along the axes: four sharp tips. */
pcl::PolygonMesh
tetrahedron ()
{
  return meshOf ({{0, 0, 0}, {20, 0, 0}, {0, 20, 0}, {0, 0, 20}}, {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}});
}

/** A thin spike: a cone of base radius `r` and height `h` on 12 segments, closed by its base. */
pcl::PolygonMesh
spike (double r, double h)
{
  std::vector<Eigen::Vector3d> v{{0, 0, 0}, {0, 0, h}};
  std::vector<std::array<int, 3>> f;
  const int n = 12;
  for (int i = 0; i < n; ++i)
    v.emplace_back (r * std::cos (2 * M_PI * i / n), r * std::sin (2 * M_PI * i / n), 0);
  for (int i = 0; i < n; ++i)
  {
    const int a = 2 + i, b = 2 + (i + 1) % n;
    f.push_back ({a, b, 1});
    f.push_back ({0, b, a});
  }
  return meshOf (v, f);
}

/** A five-armed star of thin prisms: the star polygon (arms 20 mm long, 2.5 mm from the centre at their roots)
  * extruded 3 mm. */
pcl::PolygonMesh
star ()
{
  std::vector<Eigen::Vector3d> v{{0, 0, 0}, {0, 0, 3}};
  std::vector<std::array<int, 3>> f;
  const int n = 10;
  for (int z = 0; z < 2; ++z)
    for (int i = 0; i < n; ++i)
    {
      const double r = i % 2 ? 2.5 : 20.0, a = 2 * M_PI * i / n;
      v.emplace_back (r * std::cos (a), r * std::sin (a), 3.0 * z);
    }
  for (int i = 0; i < n; ++i)
  {
    const int b0 = 2 + i, b1 = 2 + (i + 1) % n, t0 = b0 + n, t1 = b1 + n;
    f.push_back ({0, b1, b0});
    f.push_back ({1, t0, t1});
    f.push_back ({b0, b1, t1});
    f.push_back ({b0, t1, t0});
  }
  return meshOf (v, f);
}

/** A built-in phantom's surface decimated by VTK's quadric decimation to about `triangles` triangles: a coarse mesh
  * with sharp creases and thin parts, as anatomical meshes of a few hundred triangles are. */
pcl::PolygonMesh
decimated (const std::string &name, std::size_t triangles)
{
  const pcl::PolygonMesh fine = Phantom::builtIn (name)->groundTruthMesh (0.5);
  vtkSmartPointer<vtkPolyData> poly;
  pcl::io::mesh2vtk (fine, poly);
  auto dec = vtkSmartPointer<vtkQuadricDecimation>::New ();
  dec->SetInputData (poly);
  dec->SetTargetReduction (1.0 - double (triangles) / double (fine.polygons.size ()));
  dec->VolumePreservationOn ();
  dec->Update ();
  pcl::PolygonMesh out;
  pcl::io::vtk2mesh (dec->GetOutput (), out);
  return out;
}

struct MaskAgreement
{
  std::size_t pixels = 0, disagree = 0;
  double worst_mm = 0;  ///< the largest distance to the surface of a disagreeing pixel
};

/** Every pixel of a corruption-free, noise-free sweep over `mesh` (as a mesh phantom) within the phantom's box
  * (plus 2 mm, where the simulator cuts) against the mesh's winding number: inside ⇔ w > 0.5. */
MaskAgreement
masksAgainstWindingNumber (const pcl::PolygonMesh &mesh, const std::string &name, double pixel_mm)
{
  const std::string ply = tempPath (name + ".ply");
  EXPECT_EQ (pcl::io::savePolygonFilePLY (ply, mesh, true), true);
  const auto phantom = Phantom::fromMeshFile (ply);
  std::remove (ply.c_str ());
  SweepSettings s;
  s.pixel_spacing_mm = pixel_mm;
  s.frame_spacing_mm = 1.0;
  s.corruption = SweepCorruption::preset ("none");
  const SimulatedSweep sw = simulateSweep (*phantom, s);
  const TriangleMesh truth = TriangleMesh::fromPolygonMesh (sw.ground_truth);
  const Eigen::Vector3d lo = phantom->boxMin () + s.phantom_offset_mm - Eigen::Vector3d::Constant (2.0),
                        hi = phantom->boxMax () + s.phantom_offset_mm + Eigen::Vector3d::Constant (2.0);
  MaskAgreement a;
  std::vector<Eigen::Vector3d> wrong;
  const int W = sw.sequence.width, H = sw.sequence.height;
  // A pixel in every `stride` (about 300 000 winding numbers a mesh): an extruded tip covers hundreds of pixels.
  std::size_t in_box = 0;
  for (std::size_t f = 0; f < sw.sequence.frames.size (); ++f)
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
      {
        const Eigen::Vector3d p = imageToFrame (sw.probe_to_tracker_true[f] * sw.image_to_probe_true, Eigen::Vector2d (x, y));
        in_box += (p.array () >= lo.array ()).all () && (p.array () <= hi.array ()).all ();
      }
  const std::size_t stride = std::max<std::size_t> (1, in_box / 300000);
  std::size_t seen = 0;
  for (std::size_t f = 0; f < sw.sequence.frames.size (); ++f)
  {
    const Eigen::Matrix4d image_to_tracker = sw.probe_to_tracker_true[f] * sw.image_to_probe_true;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
      {
        const Eigen::Vector3d p = imageToFrame (image_to_tracker, Eigen::Vector2d (x, y));
        if ((p.array () < lo.array ()).any () || (p.array () > hi.array ()).any () || seen++ % stride)
          continue;
        ++a.pixels;
        const bool mask = sw.sequence.frames[f].pixels[std::size_t (y) * W + x] != 0;
        if (mask != (windingNumber (truth, p) > 0.5))
          wrong.push_back (p);
      }
  }
  a.disagree = wrong.size ();
  if (!wrong.empty ())
  {
    PointMatrix m (Eigen::Index (wrong.size ()), 3);
    for (std::size_t i = 0; i < wrong.size (); ++i)
      m.row (Eigen::Index (i)) = wrong[i].transpose ().cast<PointMatrix::Scalar> ();
    a.worst_mm = PointToSurfaceDistance (sw.ground_truth).distances (m).maxCoeff ();
  }
  return a;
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

TEST (MeshPhantom, FarFromTheSurfaceTheDistanceIsABoundOfTheRightSignWithinItsTolerance)
{
  // Only the nodes near the triangles get exact distances; the rest a bound from the distance transform. A box
  // 60 x 40 x 24 mm (its distance is known in closed form), points all over the phantom's sampled box and beyond.
  const Eigen::Vector3d half (30, 20, 12);
  const std::string ply = tempPath ("far_box.ply");
  ASSERT_EQ (pcl::io::savePolygonFilePLY (ply, boxMesh (half), true), true);
  const auto box = Phantom::fromMeshFile (ply);
  const double tol = box->sdfTolerance ();
  const double step = 60.0 / 96;  // the lattice: the largest extent over 96
  EXPECT_NEAR (tol, 1.5 * std::sqrt (3.0) * step, 1e-9);
  std::mt19937 rng (5);
  std::uniform_real_distribution<double> u (-1, 1);
  std::size_t far = 0, exact_values = 0;
  for (int i = 0; i < 20000; ++i)
  {
    const Eigen::Vector3d p (40 * u (rng), 30 * u (rng), 22 * u (rng));
    const bool inside = ((p.cwiseAbs () - half).array () < 0).all ();
    const double exact = (inside ? -1 : 1) * boxSurfaceDistance (p, half), d = box->sdf (p);
    ASSERT_EQ (d < 0, exact < 0) << p.transpose () << ": " << d << " vs " << exact;
    // Magnitude: at most 2·√3 steps above, √3 below (twice the tolerance decides a block of the simulator).
    ASSERT_LE (std::fabs (d), std::fabs (exact) + 2 * std::sqrt (3.0) * step + 1e-6) << p.transpose ();
    ASSERT_GE (std::fabs (d), std::fabs (exact) - std::sqrt (3.0) * step - 1e-6) << p.transpose ();
    far += std::fabs (exact) > 3 * step;
    // The tolerance at the point: 0 where the value is the exact distance (near the surface), the lattice's beyond.
    double here = -1;
    ASSERT_EQ (box->sdfWithTolerance (p, here), d);
    if (here == 0)
      ASSERT_NEAR (d, exact, 1e-9) << p.transpose ();
    else
      ASSERT_EQ (here, tol);
    exact_values += here == 0;
  }
  EXPECT_GT (far, 10000u);  // most points are where only the bound is known
  EXPECT_GT (exact_values, 1000u);
  std::remove (ply.c_str ());
}

TEST (Phantom, AScaledPhantomIsTheSameObjectLarger)
{
  // Distances, box, tolerance and the truth's vertices scale; the genus does not; a non-positive factor is refused.
  const auto torus = Phantom::builtIn ("torus");
  const auto big = Phantom::scaled (torus, 2.5);
  for (const Eigen::Vector3d &p : {Eigen::Vector3d (14, 0, 0), Eigen::Vector3d (30, 5, 2), Eigen::Vector3d (0, 0, 0)})
    EXPECT_NEAR (big->sdf (2.5 * p), 2.5 * torus->sdf (p), 1e-12) << p.transpose ();
  EXPECT_NEAR (big->sdf (Eigen::Vector3d (35, 0, 0)), -12.5, 1e-9);  // the tube's centre line 14 → 35 mm, radius 5 → 12.5
  EXPECT_NEAR (big->sdf (Eigen::Vector3d (47.5, 0, 0)), 0.0, 1e-9);
  EXPECT_TRUE (big->boxMax ().isApprox (2.5 * torus->boxMax ()));
  EXPECT_EQ (big->expectedGenus (), 1);
  EXPECT_EQ (big->name (), "torus_x2.5");
  const auto small_truth = test_shapes::meshVertices (torus->groundTruthMesh (0.5));
  const auto big_truth = test_shapes::meshVertices (big->groundTruthMesh (0.5));
  ASSERT_EQ (small_truth.size (), big_truth.size ());
  for (std::size_t i = 0; i < small_truth.size (); i += 97)
    EXPECT_LT ((big_truth[i].getVector3fMap () - 2.5f * small_truth[i].getVector3fMap ()).norm (), 1e-4f);
  const std::string ply = tempPath ("scaled_box.ply");
  ASSERT_EQ (pcl::io::savePolygonFilePLY (ply, boxMesh (Eigen::Vector3d (30, 20, 12)), true), true);
  const auto box = Phantom::fromMeshFile (ply), box3 = Phantom::scaled (box, 3);
  EXPECT_NEAR (box3->sdfTolerance (), 3 * box->sdfTolerance (), 1e-12);
  double t1 = -1, t3 = -1;
  EXPECT_NEAR (box3->sdfWithTolerance (Eigen::Vector3d (90.3, 0, 0), t3), 0.3, 1e-9);  // exact near the face
  EXPECT_NEAR (box->sdfWithTolerance (Eigen::Vector3d (30.1, 0, 0), t1), 0.1, 1e-9);
  EXPECT_EQ (t3, 0.0);
  EXPECT_EQ (t1, 0.0);
  std::remove (ply.c_str ());
  for (const double bad : {0.0, -1.0, std::numeric_limits<double>::infinity (), std::numeric_limits<double>::quiet_NaN ()})
    EXPECT_THROW (Phantom::scaled (torus, bad), std::invalid_argument) << bad;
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
  // Large bones: >= 120 mm, and a curved plate <= 2 mm thick; a genus-3 shape with 3 mm arches.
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
  for (const std::string name : {"atlas", "atlas_thin", "sacrum", "scapula"})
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

TEST (MeshPhantom, EveryMaskPixelAgreesWithTheWindingNumberOnSharpAndThinMeshes)
{
  // Sharp tips and edges, thin parts, and coarse decimated anatomy (a few hundred triangles): a sign taken from the
  // wrong feature's normal extrudes the tips into the masks (up to 15 mm on a coarse cervical vertebra).
  // Two tetrahedra touching at a tip: a vertex where two sheets meet, which has no pseudo-normal.
  const pcl::PolygonMesh pinched = meshOf ({{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}, {-10, 0, 0}, {0, -10, 0}, {0, 0, -10}},
                                           {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}, {0, 4, 5}, {0, 6, 4}, {0, 5, 6}, {4, 6, 5}});
  std::vector<std::pair<std::string, pcl::PolygonMesh>> meshes{
      {"tetrahedron", tetrahedron ()},  {"cube", boxMesh (Eigen::Vector3d (10, 10, 10))},
      {"spike", spike (1.5, 30.0)},      {"star", star ()}, {"pinched", pinched},
      {"vertebra_120", decimated ("vertebra", 120)}, {"vertebra_300", decimated ("vertebra", 300)},
      {"atlas_500", decimated ("atlas", 500)},       {"torus_300", decimated ("torus", 300)},
      {"carotid_300", decimated ("carotid", 300)},   {"sacrum_300", decimated ("sacrum", 300)}};
  // A vertebra decimated to 104 triangles whose spinous process folded onto itself (three edges of four
  // triangles): the old sign, taken after VTK's normal "repair", put 21 % of these pixels on the wrong side, up to
  // 19 mm from the surface.
  pcl::PolygonMesh folded;
  const std::string here = std::string (__FILE__).substr (0, std::string (__FILE__).rfind ('/'));
  ASSERT_GE (pcl::io::loadPolygonFilePLY (here + "/data/vertebra_decimated_120.ply", folded), 0);
  meshes.emplace_back ("vertebra_decimated_120.ply", folded);
  const double pixel = 0.25;
  std::size_t non_manifold = 0;
  for (const auto &[name, mesh] : meshes)
  {
    SCOPED_TRACE (name);
    const MeshTopology t = computeMeshTopology (mesh);
    non_manifold += t.non_manifold_edges + t.non_manifold_vertices + t.degenerate_faces;
    const MaskAgreement a = masksAgainstWindingNumber (mesh, name, pixel);
    EXPECT_GT (a.pixels, 10000u);
    // Only pixels on the surface to rounding may disagree: none farther than a hundredth of a pixel, at most 1 in 10⁴.
    EXPECT_LE (a.disagree, a.pixels / 10000) << a.disagree << " of " << a.pixels;
    EXPECT_LE (a.worst_mm, 0.01 * pixel) << a.disagree << " disagreeing pixels";
  }
  // The coarse decimations touch themselves (edges of four triangles, pinched vertices) or have zero-area
  // triangles, as coarse anatomical meshes do: the case that extruded the tips.
  EXPECT_GT (non_manifold, 0u);
}

TEST (MeshPhantom, OpenNonManifoldAndInconsistentMeshesAreRefusedNamingTheFile)
{
  auto refusal = [] (const pcl::PolygonMesh &m, const std::string &name) {
    const std::string ply = tempPath (name);
    EXPECT_EQ (pcl::io::savePolygonFilePLY (ply, m, true), true);
    std::string what;
    try
    {
      Phantom::fromMeshFile (ply);
    }
    catch (const std::runtime_error &e)
    {
      what = e.what ();
    }
    std::remove (ply.c_str ());
    EXPECT_EQ (what.rfind (ply + ": not a phantom: ", 0), 0u) << what;
    return what;
  };
  pcl::PolygonMesh open = boxMesh (Eigen::Vector3d (5, 5, 5));
  open.polygons.pop_back ();
  EXPECT_NE (refusal (open, "open.ply").find ("open"), std::string::npos);
  pcl::PolygonMesh flipped = boxMesh (Eigen::Vector3d (5, 5, 5));
  std::swap (flipped.polygons[3].vertices[1], flipped.polygons[3].vertices[2]);
  EXPECT_NE (refusal (flipped, "flipped.ply").find ("inconsistently oriented"), std::string::npos);
  // A fin: a third triangle on one of a tetrahedron's edges (open, and that edge used twice one way).
  {
    std::vector<Eigen::Vector3d> v{{0, 0, 0}, {20, 0, 0}, {0, 20, 0}, {0, 0, 20}, {10, -10, -10}};
    const pcl::PolygonMesh fin = meshOf (v, {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}, {0, 1, 4}});
    refusal (fin, "fin.ply");
  }
  // Two cubes overlapping: no local defect, but the winding number is 2 where they overlap and the signed distance
  // cannot say so: the self-test on load finds it.
  {
    pcl::PolygonMesh a = boxMesh (Eigen::Vector3d (5, 5, 5)), b = boxMesh (Eigen::Vector3d (5, 5, 5));
    pcl::PointCloud<pcl::PointXYZ> va, vb;
    pcl::fromPCLPointCloud2 (a.cloud, va);
    pcl::fromPCLPointCloud2 (b.cloud, vb);
    for (auto &p : vb)
      p.x += 3.f, p.y += 2.f, p.z += 1.f;
    for (const auto &p : vb)
      va.push_back (p);
    for (auto t : b.polygons)
    {
      for (auto &i : t.vertices)
        i += 8;
      a.polygons.push_back (t);
    }
    pcl::toPCLPointCloud2 (va, a.cloud);
    EXPECT_NE (refusal (a, "overlap.ply").find ("winding number"), std::string::npos);
  }
  // Inside out as a whole: accepted, turned outward (the truth mesh too).
  pcl::PolygonMesh inverted = tetrahedron ();
  for (auto &t : inverted.polygons)
    std::swap (t.vertices[1], t.vertices[2]);
  const std::string ply = tempPath ("inverted.ply");
  ASSERT_EQ (pcl::io::savePolygonFilePLY (ply, inverted, true), true);
  const auto ph = Phantom::fromMeshFile (ply);
  std::remove (ply.c_str ());
  EXPECT_LT (ph->sdf (Eigen::Vector3d (2, 2, 2)), 0);
  EXPECT_GT (ph->sdf (Eigen::Vector3d (-2, -2, -2)), 0);
  EXPECT_GT (computeMeshTopology (ph->groundTruthMesh ()).volume, 0);
  // The genus is the mesh's: a decimated torus has genus 1.
  const std::string torus = tempPath ("torus_genus.ply");
  ASSERT_EQ (pcl::io::savePolygonFilePLY (torus, decimated ("torus", 300), true), true);
  EXPECT_EQ (Phantom::fromMeshFile (torus)->expectedGenus (), 1);
  std::remove (torus.c_str ());
}

