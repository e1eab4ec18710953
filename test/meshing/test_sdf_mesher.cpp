// SdfMesher's cavity filling: an enclosed region of f > iso is turned inside; holes that reach the border are not.
#include "test_shapes.h"
#include "test_support.h"

#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/meshing/sdf_mesher.h>
#include <pcl_neural_sdf/sdf/neural_sdf_options.h>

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

TEST (SdfMesher, FillCavitiesIsOnInTheFastAndGridPresetsAndOffInTheReference)
{
  EXPECT_TRUE (NeuralSdfOptions::preset ("fast").fill_cavities);
  EXPECT_TRUE (NeuralSdfOptions::preset ("grid").fill_cavities);
  for (const char *p : {"funsr", "paper", "neural_pull", "scc_only", "adl_only"})
    EXPECT_FALSE (NeuralSdfOptions::preset (p).fill_cavities) << p;
  EXPECT_FALSE (SdfMesher ().getFillCavities ());
}
