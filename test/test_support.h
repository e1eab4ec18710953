// Helpers shared by the test programs: scratch files, a tiny learner configuration, meshes of analytic shapes.
#pragma once

#include <pcl_neural_sdf/sdf/sdf_presets.h>
#include <pcl_neural_sdf/meshing/sdf_mesher.h>
#include <pcl_neural_sdf/sdf/sdf_options.h>

#include <gtest/gtest.h>

#include <pcl/PolygonMesh.h>
#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <vector>
#include <sys/stat.h>
#include <unistd.h>

namespace test_support
{
/** A path in the test's temporary folder, unique to this process. */
inline std::string
tempPath (const std::string &name)
{
  return ::testing::TempDir () + "pns_" + std::to_string (::getpid ()) + "_" + name;
}

inline bool
exists (const std::string &p)
{
  struct stat st;
  return ::stat (p.c_str (), &st) == 0;
}

/** A tiny, fast network (the reference's settings, scaled down): enough to exercise every code path, not to be
  * accurate. */
inline pcl_neural_sdf::SdfOptions
tinyOptions ()
{
  pcl_neural_sdf::SdfOptions o = pcl_neural_sdf::SdfPresets::get ("funsr");
  o.network.hidden_layers = 2;
  o.network.hidden_width = 32;
  o.network.skip_layer = 1;
  o.discriminator.width = 16;
  o.sampling.knn_k = 10;
  o.sampling.queries_per_point = 5;
  o.sampling.uniform_queries = 500;
  o.sampling.inner_lattice = 10;
  o.sampling.outer_lattice = 8;
  o.schedule.iterations = 20;
  o.schedule.warmup_iterations = 5;
  o.schedule.batch_size = 256;
  o.meshing.resolution = 24;
  o.threads = 1;
  return o;
}

/** A mesh of the vertices `v` and the triangles `f` (their orientation as given). */
inline pcl::PolygonMesh
meshOf (const std::vector<Eigen::Vector3d> &v, const std::vector<std::array<int, 3>> &f)
{
  pcl::PointCloud<pcl::PointXYZ> c;
  for (const auto &p : v)
    c.push_back (pcl::PointXYZ (float (p.x ()), float (p.y ()), float (p.z ())));
  pcl::PolygonMesh m;
  pcl::toPCLPointCloud2 (c, m.cloud);
  for (const auto &t : f)
  {
    pcl::Vertices tri;
    tri.vertices = {t[0], t[1], t[2]};
    m.polygons.push_back (tri);
  }
  return m;
}

using Sdf = std::function<double (const Eigen::Vector3d &)>;

/** The zero level set of `f` on [-half, half]³ by a configured mesher (its report in `report`). */
inline pcl::PolygonMesh
meshWith (const pcl_neural_sdf::SdfMesher &m, const Sdf &f, double half,
          pcl_neural_sdf::SdfMesher::Report *report = nullptr)
{
  pcl::PolygonMesh mesh;
  m.extract (
      [&] (const float *x, std::size_t n, float *out) {
        for (std::size_t i = 0; i < n; ++i)
          out[i] = float (f (Eigen::Vector3d (x[3 * i], x[3 * i + 1], x[3 * i + 2])));
      },
      Eigen::Vector3d::Constant (-half), Eigen::Vector3d::Constant (half), mesh, report);
  return mesh;
}

/** The zero level set of `f` on [-half, half]³ (the library's mesher; its report in `report`). */
inline pcl::PolygonMesh
meshOf (const Sdf &f, double half, int resolution = 80, bool fill_cavities = false,
        pcl_neural_sdf::SdfMesher::Report *report = nullptr)
{
  pcl_neural_sdf::SdfMesher m;
  m.setResolution (resolution);
  m.setFillCavities (fill_cavities);
  return meshWith (m, f, half, report);
}

inline double
torusSdf (const Eigen::Vector3d &p, double R, double r)
{
  return std::hypot (std::hypot (p.x (), p.y ()) - R, p.z ()) - r;
}

/** An open cylinder (no caps) of radius r, height h, n segments around, m rings. */
inline pcl::PolygonMesh
openCylinder (double r, double h, int n, int m)
{
  pcl::PointCloud<pcl::PointXYZ> v;
  for (int j = 0; j <= m; ++j)
    for (int i = 0; i < n; ++i)
      v.push_back (pcl::PointXYZ (float (r * std::cos (2 * M_PI * i / n)), float (r * std::sin (2 * M_PI * i / n)), float (h * j / m)));
  pcl::PolygonMesh mesh;
  pcl::toPCLPointCloud2 (v, mesh.cloud);
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < n; ++i)
    {
      const int a = j * n + i, b = j * n + (i + 1) % n, c = a + n, d = b + n;
      for (const auto &tri : {std::array<int, 3>{a, b, d}, std::array<int, 3>{a, d, c}})
      {
        pcl::Vertices t;
        t.vertices.assign (tri.begin (), tri.end ());
        mesh.polygons.push_back (t);
      }
    }
  return mesh;
}
} // namespace test_support
