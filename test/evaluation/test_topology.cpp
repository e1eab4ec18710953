// Mesh topology: components, genus, boundaries, orientation; the largest components.
#include "test_shapes.h"
#include "test_support.h"

#include <pcl_neural_sdf/evaluation/contour_overlap.h>
#include <pcl_neural_sdf/evaluation/gaussian_curvature.h>
#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/meshing/sdf_mesher.h>
#include <pcl_neural_sdf/sdf/sdf_trainer.h>
#include <pcl_neural_sdf/sdf/query_sampling.h>
#include <pcl_neural_sdf/surface/neural_implicit_surface.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <set>
#include <algorithm>
#include <array>
#include <functional>

using namespace pcl_neural_sdf;
using namespace test_support;

namespace
{
pcl::PolygonMesh
makeMesh (const std::vector<Eigen::Vector3f> &v, const std::vector<std::array<int, 3>> &f)
{
  std::vector<Eigen::Vector3d> d;
  for (const auto &p : v)
    d.push_back (p.cast<double> ());
  return test_support::meshOf (d, f);
}

pcl::PolygonMesh
tetrahedron (const Eigen::Vector3f &o)
{
  return makeMesh ({o, o + Eigen::Vector3f (1, 0, 0), o + Eigen::Vector3f (0, 1, 0), o + Eigen::Vector3f (0, 0, 1)},
                   {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}});
}
} // namespace

TEST (Topology, TetrahedronAndTwoComponents)
{
  const auto t = computeMeshTopology (tetrahedron (Eigen::Vector3f::Zero ()));
  EXPECT_EQ (t.vertices, 4u);
  EXPECT_EQ (t.edges, 6u);
  EXPECT_EQ (t.euler_characteristic, 2);
  EXPECT_EQ (t.genus, 0);
  EXPECT_TRUE (t.watertight);
  EXPECT_TRUE (t.consistently_oriented);
  EXPECT_NEAR (t.volume, 1.0 / 6.0, 1e-9);
  // Two disjoint tetrahedra.
  auto a = tetrahedron (Eigen::Vector3f::Zero ());
  pcl::PointCloud<pcl::PointXYZ> va, vb;
  pcl::fromPCLPointCloud2 (a.cloud, va);
  auto b = tetrahedron (Eigen::Vector3f (5, 0, 0));
  pcl::fromPCLPointCloud2 (b.cloud, vb);
  va += vb;
  pcl::toPCLPointCloud2 (va, a.cloud);
  for (auto p : b.polygons)
  {
    for (auto &i : p.vertices)
      i += 4;
    a.polygons.push_back (p);
  }
  const auto t2 = computeMeshTopology (a);
  EXPECT_EQ (t2.components, 2u);
  EXPECT_EQ (t2.euler_characteristic, 4);
  // An open surface: drop one face → one boundary loop, χ = 1, genus 0, not watertight.
  auto open = tetrahedron (Eigen::Vector3f::Zero ());
  open.polygons.pop_back ();
  const auto t3 = computeMeshTopology (open);
  EXPECT_EQ (t3.boundary_loops, 1u);
  EXPECT_EQ (t3.genus, 0);
  EXPECT_FALSE (t3.watertight);
  // Non-triangle faces are an error.
  auto quad = tetrahedron (Eigen::Vector3f::Zero ());
  quad.polygons[0].vertices.push_back (3);
  EXPECT_THROW (computeMeshTopology (quad), std::invalid_argument);
}

TEST (Topology, MeshedSphereIsWatertightGenusZeroOutward)
{
  SdfMesher mesher;
  mesher.setResolution (40);
  pcl::PolygonMesh mesh;
  SdfMesher::Report rep;
  mesher.setOutputTransform (2.0, Eigen::Vector3d (10, 0, 0));
  mesher.extract (
      [] (const float *x, std::size_t n, float *out) {
        for (std::size_t i = 0; i < n; ++i)
          out[i] = std::sqrt (x[3 * i] * x[3 * i] + x[3 * i + 1] * x[3 * i + 1] + x[3 * i + 2] * x[3 * i + 2]) - 0.4f;
      },
      Eigen::Vector3d::Constant (-0.5), Eigen::Vector3d::Constant (0.5), mesh, &rep);
  const auto t = computeMeshTopology (mesh);
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (t.genus, 0);
  EXPECT_TRUE (t.watertight);
  EXPECT_TRUE (t.consistently_oriented);
  EXPECT_EQ (t.non_manifold_vertices, 0u);
  // Outward: positive volume ≈ 4/3 π (0.8)³ after the ×2 output scale.
  EXPECT_NEAR (t.volume, 4.0 / 3.0 * M_PI * 0.512, 0.03);
  for (const auto &p : test_shapes::meshVertices (mesh))
    EXPECT_NEAR ((Eigen::Vector3f (p.x, p.y, p.z) - Eigen::Vector3f (10, 0, 0)).norm (), 0.8f, 0.01f);
  // Coarse-to-fine evaluated far fewer nodes than the dense grid, and gives the same surface.
  SdfMesher dense = mesher;
  dense.setDense (true);
  pcl::PolygonMesh mesh_dense;
  SdfMesher::Report rep_dense;
  dense.extract (
      [] (const float *x, std::size_t n, float *out) {
        for (std::size_t i = 0; i < n; ++i)
          out[i] = std::sqrt (x[3 * i] * x[3 * i] + x[3 * i + 1] * x[3 * i + 1] + x[3 * i + 2] * x[3 * i + 2]) - 0.4f;
      },
      Eigen::Vector3d::Constant (-0.5), Eigen::Vector3d::Constant (0.5), mesh_dense, &rep_dense);
  EXPECT_LT (rep.evaluations, rep_dense.evaluations);
  EXPECT_EQ (mesh.polygons.size (), mesh_dense.polygons.size ());
  EXPECT_EQ (mesh.cloud.data, mesh_dense.cloud.data);
}

TEST (EvaluationTopology, CubeTorusDoubleTorusTwoSpheresOpenCylinder)
{
  const auto cube = meshOf ([] (const Eigen::Vector3d &p) { return p.cwiseAbs ().maxCoeff () - 1.0; }, 1.5, 30);
  auto t = computeMeshTopology (cube);
  EXPECT_EQ (t.euler_characteristic, 2);
  EXPECT_EQ (t.genus, 0);
  EXPECT_NEAR (t.volume, 8.0, 0.2);  // marching cubes (0.1 cells) bevels the 12 edges

  const auto torus = meshOf ([] (const Eigen::Vector3d &p) { return torusSdf (p, 1.0, 0.4); }, 1.6);
  t = computeMeshTopology (torus);
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (t.genus, 1);
  EXPECT_EQ (t.euler_characteristic, 0);

  const auto double_torus = meshOf (
      [] (const Eigen::Vector3d &p) {
        return std::min (torusSdf (p - Eigen::Vector3d (-0.9, 0, 0), 0.8, 0.3), torusSdf (p - Eigen::Vector3d (0.9, 0, 0), 0.8, 0.3));
      },
      2.0, 120);
  t = computeMeshTopology (double_torus);
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (t.genus, 2);
  EXPECT_EQ (t.euler_characteristic, -2);

  const auto two = meshOf (
      [] (const Eigen::Vector3d &p) {
        return std::min ((p - Eigen::Vector3d (-0.8, 0, 0)).norm () - 0.5, (p - Eigen::Vector3d (0.8, 0, 0)).norm () - 0.5);
      },
      1.5, 60);
  t = computeMeshTopology (two);
  EXPECT_EQ (t.components, 2u);
  EXPECT_EQ (t.genus, 0);
  EXPECT_EQ (t.euler_characteristic, 4);

  t = computeMeshTopology (openCylinder (1.0, 2.0, 32, 8));
  EXPECT_EQ (t.boundary_loops, 2u);
  EXPECT_EQ (t.genus, 0);
  EXPECT_EQ (t.euler_characteristic, 0);
  EXPECT_FALSE (t.watertight);
}

TEST (EvaluationTopology, LargestComponentsKeepTheBiggestPiecesWhole)
{
  // A torus, a large sphere and a small one: by faces (area) the sphere of radius 1.1 comes first, then the torus.
  const auto mesh = meshOf (
      [] (const Eigen::Vector3d &p) {
        return std::min ({torusSdf (p, 1.0, 0.3), (p - Eigen::Vector3d (2.6, 0, 0)).norm () - 1.1,
                          (p - Eigen::Vector3d (-2.2, 0, 0)).norm () - 0.2});
      },
      4.0, 160);
  const auto all = computeMeshTopology (mesh);
  ASSERT_EQ (all.components, 3u);
  std::vector<std::size_t> faces = all.component_faces;
  std::sort (faces.rbegin (), faces.rend ());

  auto t = computeMeshTopology (largestComponents (mesh, 1));
  EXPECT_EQ (t.components, 1u);
  EXPECT_EQ (t.faces, faces[0]);
  EXPECT_EQ (t.genus, 0);  // the large sphere
  EXPECT_TRUE (t.watertight);

  t = computeMeshTopology (largestComponents (mesh, 2));
  EXPECT_EQ (t.components, 2u);
  EXPECT_EQ (t.faces, faces[0] + faces[1]);
  EXPECT_EQ (t.genus, 1);  // + the torus
  EXPECT_EQ (t.vertices + (all.faces - t.faces) / 2 + 2, all.vertices);  // the small sphere's V = F/2 + 2 dropped

  EXPECT_EQ (computeMeshTopology (largestComponents (mesh, 5)).faces, all.faces);
}
