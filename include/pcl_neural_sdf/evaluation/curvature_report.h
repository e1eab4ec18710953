// The paper's curvature statistics of a mesh as tables: per vertex and across radii, summarised, with their densities
// (what pcl_mesh_curvature writes and pcl_mesh_render -kde plots).
#pragma once

#include <pcl_neural_sdf/evaluation/gaussian_curvature.h>
#include <pcl_neural_sdf/io/json_writer.h>

#include <pcl/PolygonMesh.h>

#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** Gaussian curvature per vertex (1/length² of the mesh's units) and in balls of each radius on the mesh scaled to unit
  * size (a density per unit area), each summarised (mean, median, quartiles, kernel density). */
struct CurvatureReport
{
  GaussianCurvature vertex;
  long euler_characteristic = 0;                ///< of the mesh as given (Gauss–Bonnet: Σ deficit = 2π χ when closed)
  std::vector<std::string> labels;              ///< "vertex", then each radius as printed ("0.05")
  std::vector<DistributionSummary> summaries;   ///< one per label
};

/** Throws std::invalid_argument when there are no radii or one is outside (0, 0.5] (on the unit-size mesh a larger
  * ball holds most of it). */
void checkBallRadii (const std::vector<double> &radii);

/** Throws std::invalid_argument naming the problem: radii as checkBallRadii, an empty mesh, non-triangle faces or
  * non-finite vertices. */
CurvatureReport curvatureReport (const pcl::PolygonMesh &mesh, const std::vector<double> &radii);

/** "radius,mean,median,q1,q3,iqr", one row per label. */
std::string curvatureSummaryCsv (const CurvatureReport &r);
/** "radius,x,density": the kernel density of each label. */
std::string curvatureDensityCsv (const CurvatureReport &r);
/** "x,y,z,angle_deficit,mixed_area,K" per vertex of the welded mesh (what the values index). */
std::string vertexCurvatureCsv (const CurvatureReport &r);
/** label → {mean, median, q1, q3, iqr}. */
Json curvatureSummaryJson (const CurvatureReport &r);

/** Densities read back from a curvatureDensityCsv file: labels in file order, one (x, density) curve each. */
struct CurvatureDensities
{
  std::vector<std::string> labels;
  std::vector<std::vector<double>> x, density;
};
/** Throws std::runtime_error "<path>: <problem>" (cannot open, not that header, a line that is not label,x,density). */
CurvatureDensities readCurvatureDensityCsv (const std::string &path);
} // namespace pcl_neural_sdf
