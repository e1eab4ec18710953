// Analytic shapes for the tests.
#pragma once

#include <pcl_neural_sdf/sdf/normalisation.h>

#include <pcl/PolygonMesh.h>
#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <random>
#include <vector>

namespace test_shapes
{
/** A solid torus (ring radius R, tube radius r, axis z) filled with points on a lattice of spacing h, shifted to c:
  * the shape of a volumetric point cloud from voxelised masks. */
inline pcl::PointCloud<pcl::PointXYZ>::Ptr
solidTorus (double R, double r, double h, const Eigen::Vector3d &c)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  const int n = int ((R + r) / h) + 2, nz = int (r / h) + 2;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -nz; k <= nz; ++k)
      {
        const double x = i * h, y = j * h, z = k * h;
        const double a = std::hypot (x, y) - R;
        if (a * a + z * z <= r * r)
          cloud->push_back (pcl::PointXYZ (float (x + c.x ()), float (y + c.y ()), float (z + c.z ())));
      }
  return cloud;
}

/** An open surface: points on the upper half of a sphere of radius r (a scan of a dome), deterministic spiral points. */
inline pcl::PointCloud<pcl::PointXYZ>::Ptr
openHemisphere (double r, std::size_t n)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  const double golden = 3.14159265358979 * (3.0 - std::sqrt (5.0));
  for (std::size_t i = 0; i < n; ++i)
  {
    const double z = 1.0 - (double (i) + 0.5) / double (n), rho = std::sqrt (1.0 - z * z), phi = golden * double (i);
    cloud->push_back (pcl::PointXYZ (float (r * rho * std::cos (phi)), float (r * rho * std::sin (phi)), float (r * z)));
  }
  return cloud;
}

/** Points on the surface of a box centred at 0 with half extents h (a plate where h.z is small: a sheet-metal part),
  * area-uniform over its six faces, with Gaussian noise σ per axis; `normals`, where given, gets each point's face
  * normal. */
inline pcl::PointCloud<pcl::PointXYZ>::Ptr
boxSurface (const Eigen::Vector3d &h, std::size_t n, double sigma, unsigned seed, std::vector<Eigen::Vector3d> *normals = nullptr)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  std::mt19937 rng (seed);
  std::uniform_real_distribution<double> unit (-1.0, 1.0), pick (0.0, 1.0);
  std::normal_distribution<double> noise (0.0, sigma > 0 ? sigma : 1.0);
  const double area[3] = {h.y () * h.z (), h.x () * h.z (), h.x () * h.y ()};  // the faces normal to x, y, z
  const double total = area[0] + area[1] + area[2];
  while (cloud->size () < n)
  {
    const double a = pick (rng) * total;
    const int axis = a < area[0] ? 0 : a < area[0] + area[1] ? 1 : 2;
    const double side = pick (rng) < 0.5 ? -1.0 : 1.0;
    Eigen::Vector3d p (unit (rng) * h.x (), unit (rng) * h.y (), unit (rng) * h.z ());
    p[axis] = side * h[axis];
    if (normals)
    {
      Eigen::Vector3d nrm = Eigen::Vector3d::Zero ();
      nrm[axis] = side;
      normals->push_back (nrm);
    }
    if (sigma > 0)
      p += Eigen::Vector3d (noise (rng), noise (rng), noise (rng));
    cloud->push_back (pcl::PointXYZ (float (p.x ()), float (p.y ()), float (p.z ())));
  }
  return cloud;
}

/** Unsigned distance from p to the surface of the box centred at 0 with half extents h. */
inline double
boxDistance (const Eigen::Vector3d &p, const Eigen::Vector3d &h)
{
  const Eigen::Vector3d q = p.cwiseAbs () - h;
  const double outside = q.cwiseMax (0.0).norm (), inside = std::min (q.maxCoeff (), 0.0);
  return std::fabs (outside + inside);
}

/** Unsigned distance from p to the torus surface. */
inline double
torusDistance (const Eigen::Vector3d &p, double R, double r, const Eigen::Vector3d &c)
{
  const Eigen::Vector3d q = p - c;
  return std::fabs (std::hypot (std::hypot (q.x (), q.y ()) - R, q.z ()) - r);
}

inline pcl_neural_sdf::PointMatrix
toMatrix (const pcl::PointCloud<pcl::PointXYZ> &cloud)
{
  pcl_neural_sdf::PointMatrix m (cloud.size (), 3);
  for (std::size_t i = 0; i < cloud.size (); ++i)
    m.row (i) << cloud[i].x, cloud[i].y, cloud[i].z;
  return m;
}

inline pcl_neural_sdf::PointMatrix
randomPoints (std::size_t n, std::uint64_t seed, float lo = -1.f, float hi = 1.f)
{
  std::mt19937_64 rng (seed);
  std::uniform_real_distribution<float> u (lo, hi);
  pcl_neural_sdf::PointMatrix m (n, 3);
  for (std::size_t i = 0; i < n; ++i)
    m.row (i) << u (rng), u (rng), u (rng);
  return m;
}

inline pcl::PointCloud<pcl::PointXYZ>
meshVertices (const pcl::PolygonMesh &mesh)
{
  pcl::PointCloud<pcl::PointXYZ> v;
  pcl::fromPCLPointCloud2 (mesh.cloud, v);
  return v;
}
} // namespace test_shapes
