#include <pcl_neural_sdf/evaluation/distance_colour.h>
#include <pcl_neural_sdf/mesh/triangle_mesh.h>

#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pcl_neural_sdf
{
std::array<std::uint8_t, 3>
distanceColour (double distance, double max)
{
  const double t = distance > 0 && max > 0 ? std::min (1.0, distance / max) : 0.0;
  return {std::uint8_t (255 * t), std::uint8_t (255 * (1 - std::fabs (2 * t - 1))), std::uint8_t (255 * (1 - t))};
}

pcl::PolygonMesh
colourByDistance (const pcl::PolygonMesh &mesh, const Eigen::VectorXd &distances, double max)
{
  if (!(max > 0))
    throw std::invalid_argument ("the colour scale's maximum must be > 0");
  const TriangleMesh m = TriangleMesh::fromPolygonMesh (mesh);
  if (std::size_t (distances.size ()) != m.vertices.size ())
    throw std::invalid_argument ("one distance per vertex needed (" + std::to_string (distances.size ()) + " for " +
                                 std::to_string (m.vertices.size ()) + " vertices)");
  pcl::PointCloud<pcl::PointXYZRGB> c;
  c.reserve (m.vertices.size ());
  for (std::size_t i = 0; i < m.vertices.size (); ++i)
  {
    const auto rgb = distanceColour (distances[Eigen::Index (i)], max);
    pcl::PointXYZRGB p;
    p.x = m.vertices[i].x;
    p.y = m.vertices[i].y;
    p.z = m.vertices[i].z;
    p.r = rgb[0];
    p.g = rgb[1];
    p.b = rgb[2];
    c.push_back (p);
  }
  pcl::PolygonMesh out = mesh;
  pcl::toPCLPointCloud2 (c, out.cloud);
  return out;
}
} // namespace pcl_neural_sdf
