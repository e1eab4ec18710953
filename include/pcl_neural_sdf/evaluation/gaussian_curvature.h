#pragma once

#include <pcl/PolygonMesh.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** Discrete Gaussian curvature. Per vertex: the angle deficit (2π − Σθ, π − Σθ on the boundary) and the
  * mixed Voronoi area (Meyer et al. 2003); K = deficit / area. Σ deficit = 2πχ on a closed mesh (Gauss–Bonnet).
  * Computed on the welded mesh (weldMesh): per-vertex values index its vertices. */
struct GaussianCurvature
{
  Eigen::VectorXd angle_deficit;  ///< per vertex (radians)
  Eigen::VectorXd mixed_area;     ///< per vertex
  Eigen::VectorXd curvature;      ///< deficit / area (1/length²); 0 where the area is 0
  double total_deficit = 0;       ///< Σ deficit
  pcl::PointCloud<pcl::PointXYZ> vertices;  ///< the welded mesh's vertices, which the values above index
};

/** Throws std::invalid_argument on an empty mesh, non-triangle faces or non-finite vertices. */
GaussianCurvature computeGaussianCurvature (const pcl::PolygonMesh &mesh);

/** Statistics of a sample: mean, median, interquartile range and a Gaussian kernel density estimate. */
struct DistributionSummary
{
  double mean = 0, median = 0, q1 = 0, q3 = 0, iqr = 0;
  std::vector<double> kde_x, kde_density;  ///< Silverman's bandwidth, on [q01 − 3h, q99 + 3h]
};
DistributionSummary summarise (const Eigen::VectorXd &values, int kde_points = 128);

/** The paper's curvature "across radii": the mesh is scaled to unit size (largest bounding-box extent 1); for each
  * vertex, the integral of Gaussian curvature over the geodesic-free ball of radius r, Σ deficit of the vertices within
  * r (kd-tree), divided by the ball's area π r² (a curvature density comparable across radii). One vector per radius. */
std::vector<Eigen::VectorXd> ballCurvature (const pcl::PolygonMesh &mesh, const std::vector<double> &radii);
} // namespace pcl_neural_sdf
