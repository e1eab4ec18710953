#pragma once

#include <pcl/PolygonMesh.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pcl_neural_sdf
{
struct RenderOptions
{
  int width = 1000, height = 800;
  double scalar_max = 2.0;           ///< colour scale [0, scalar_max] (distanceColour: blue → green → red), fixed and printed on the bar
  std::string scalar_title = "distance (mm)";
  std::string title;                 ///< text at the top
  double azimuth = 30, elevation = 20;  ///< camera, degrees, around the mesh centre
};

/** Renders the mesh to a PNG (VTK, off-screen), coloured by per-vertex `scalars` with a scalar bar, or plain grey
  * when `scalars` is empty. Needs an X display (run under `xvfb-run -a` on a headless machine); throws
  * std::runtime_error without one, instead of letting VTK abort. */
void renderMeshPng (const std::string &path, const pcl::PolygonMesh &mesh, const Eigen::VectorXd &scalars,
                    const RenderOptions &options = RenderOptions ());

/** A line plot (VTK charts) of several curves y(x) with a legend, to a PNG. Same display rule. */
void plotCurvesPng (const std::string &path, const std::vector<std::string> &names, const std::vector<std::vector<double>> &xs,
                    const std::vector<std::vector<double>> &ys, const std::string &x_title, const std::string &y_title,
                    const std::string &title, int width = 900, int height = 600);
} // namespace pcl_neural_sdf
