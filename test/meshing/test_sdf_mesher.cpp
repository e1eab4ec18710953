// SdfMesher's cavity filling: an enclosed region of f > iso is turned inside; holes that reach the border are not.
// Its piece filter: closed pieces under a volume are removed, the rest left as they were.
#include "test_shapes.h"
#include "test_support.h"

#include <pcl_neural_sdf/sdf/sdf_presets.h>
#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/mesh/components.h>
#include <pcl_neural_sdf/meshing/sdf_mesher.h>
#include <pcl_neural_sdf/sdf/sdf_options.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace pcl_neural_sdf;
using namespace test_support;

namespace
{
pcl::PolygonMesh
mesh (const Sdf &f, bool fill, SdfMesher::Report &rep)
{
  return meshOf (f, 1.0, 48, fill, &rep);
}

double
ballVolume (double r)
{
  return 4.0 / 3.0 * M_PI * r * r * r;
}
} // namespace

TEST (SdfMesher, FillCavitiesTurnsAnEnclosedPocketInsideAndLeavesTheOuterSurface)
{
  // A ball of radius 0.8 with a spherical cavity of 0.4 and a ball of 0.15 floating in the cavity.
  const Sdf hollow = [] (const Eigen::Vector3d &p) {
    const double r = p.norm ();
    return std::min (std::max (r - 0.8, 0.4 - r), r - 0.15);
  };
  SdfMesher::Report kept, filled;
  const auto t_kept = computeMeshTopology (mesh (hollow, false, kept));
  EXPECT_EQ (t_kept.components, 3u);
  EXPECT_EQ (kept.cavities_filled, 0u);
  EXPECT_NEAR (t_kept.volume, ballVolume (0.8) - ballVolume (0.4) + ballVolume (0.15), 0.05);

  const pcl::PolygonMesh m = mesh (hollow, true, filled);
  const auto t = computeMeshTopology (m);
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (t.genus, 0);
  EXPECT_TRUE (t.watertight);
  EXPECT_EQ (filled.cavities_filled, 1u);
  EXPECT_GT (filled.cavity_nodes, 0u);
  EXPECT_NEAR (t.volume, ballVolume (0.8), 0.05);
  // Only the outer sphere is left, where it was.
  for (const auto &p : test_shapes::meshVertices (m))
    EXPECT_NEAR (Eigen::Vector3f (p.x, p.y, p.z).norm (), 0.8f, 0.01f);
}

TEST (SdfMesher, FillCavitiesKeepsHolesThatReachTheBorderAndSeparatePieces)
{
  // A torus's hole and the gap between two balls reach the box border: nothing to fill, the same mesh bit for bit.
  const Sdf torus_and_ball = [] (const Eigen::Vector3d &p) {
    return std::min (torusSdf (p - Eigen::Vector3d (0, 0, -0.4), 0.5, 0.2), (p - Eigen::Vector3d (0, 0, 0.5)).norm () - 0.3);
  };
  SdfMesher::Report kept, filled;
  const pcl::PolygonMesh a = mesh (torus_and_ball, false, kept), b = mesh (torus_and_ball, true, filled);
  EXPECT_EQ (filled.cavities_filled, 0u);
  EXPECT_EQ (filled.cavity_nodes, 0u);
  EXPECT_EQ (a.cloud.data, b.cloud.data);
  ASSERT_EQ (a.polygons.size (), b.polygons.size ());
  const auto t = computeMeshTopology (b);
  EXPECT_EQ (t.components, 2u);
  EXPECT_EQ (t.genus, 1);
}

TEST (SdfMesher, FillCavitiesIsOnInTheSmallNetworkAndGridPresetsAndOffInTheReference)
{
  EXPECT_TRUE (SdfPresets::get ("small_network").meshing.fill_cavities);
  EXPECT_TRUE (SdfPresets::get ("grid").meshing.fill_cavities);
  for (const char *p : {"funsr", "paper", "neural_pull", "scc_only", "adl_only"})
    EXPECT_FALSE (SdfPresets::get (p).meshing.fill_cavities) << p;
  EXPECT_FALSE (SdfMesher ().getFillCavities ());
}

TEST (SdfMesher, MinPieceVolumeRemovesCrumbsAndKeepsTheRestAsItWas)
{
  // A ball of radius 0.6 and a crumb of radius 0.06 (0.0009 in volume) beside it, and a second ball of 0.2 (0.034).
  const Sdf balls = [] (const Eigen::Vector3d &p) {
    return std::min ({p.norm () - 0.6, (p - Eigen::Vector3d (0.8, 0.8, 0.8)).norm () - 0.06,
                      (p - Eigen::Vector3d (-0.75, -0.75, 0.75)).norm () - 0.2});
  };
  SdfMesher::Report all_rep, rep;
  const pcl::PolygonMesh all = mesh (balls, false, all_rep);
  ASSERT_EQ (computeMeshTopology (all).components, 3u);
  EXPECT_EQ (all_rep.pieces_removed, 0u);

  SdfMesher m;
  m.setResolution (48);
  m.setMinPieceVolume (0.01);
  const pcl::PolygonMesh kept = meshWith (m, balls, 1.0, &rep);
  const auto t = computeMeshTopology (kept);
  EXPECT_EQ (t.components, 2u);
  EXPECT_TRUE (t.watertight);
  EXPECT_EQ (rep.pieces_removed, 1u);
  EXPECT_EQ (rep.piece_faces_removed, all.polygons.size () - kept.polygons.size ());
  EXPECT_GT (rep.piece_faces_removed, 0u);
  EXPECT_NEAR (t.volume, computeMeshTopology (all).volume, 0.002);  // only the crumb's ~0.0009 went
  for (const auto &p : test_shapes::meshVertices (kept))
    EXPECT_GT ((Eigen::Vector3f (p.x, p.y, p.z) - Eigen::Vector3f (0.8f, 0.8f, 0.8f)).norm (), 0.2f);
}

TEST (MeshComponents, RemoveSmallComponentsMeasuresVolumeFarFromTheOrigin)
{
  // The same two balls 1000 units from the origin: the crumb's volume is measured about its own vertex, so it goes
  // and the large ball stays (by coordinates' products it would be lost in rounding).
  const Sdf two = [] (const Eigen::Vector3d &p) {
    return std::min (p.norm () - 0.5, (p - Eigen::Vector3d (0.75, 0.75, 0.75)).norm () - 0.08);
  };
  SdfMesher m;
  m.setResolution (48);
  m.setOutputTransform (1.0, Eigen::Vector3d (1000, -1000, 1000));
  const pcl::PolygonMesh mesh_far = meshWith (m, two, 1.0);
  ASSERT_EQ (computeMeshTopology (mesh_far).components, 2u);
  pcl::PolygonMesh copy = mesh_far;
  EXPECT_EQ (removeSmallComponents (copy, 0.0), 0u);  // 0 keeps all
  EXPECT_EQ (copy.polygons.size (), mesh_far.polygons.size ());
  std::size_t faces = 0;
  EXPECT_EQ (removeSmallComponents (copy, 0.01, &faces), 1u);  // the crumb: 4/3 pi 0.08^3 = 0.0021
  EXPECT_GT (faces, 0u);
  const auto t = computeMeshTopology (copy);
  EXPECT_EQ (t.components, 1u);
  EXPECT_NEAR (t.volume, 4.0 / 3.0 * M_PI * 0.125, 0.01);
  EXPECT_EQ (removeSmallComponents (copy, 1.0), 1u);  // and the ball itself under a larger bound
  EXPECT_TRUE (copy.polygons.empty ());
}

TEST (SdfMesher, MinPieceIsOnInTheGridPresetAndOffInTheReference)
{
  EXPECT_EQ (SdfPresets::get ("grid").meshing.min_piece_volume, 1.0);
  for (const char *p : {"funsr", "paper", "neural_pull", "scc_only", "adl_only"})
    EXPECT_EQ (SdfPresets::get (p).meshing.min_piece_volume, 0.0) << p;
  EXPECT_EQ (SdfMesher ().getMinPieceVolume (), 0.0);
}
