// pcl_mesh_render: a PNG of a mesh coloured by its distance to a reference (with a scalar bar), or a plot of the
// curvature densities written by pcl_mesh_curvature -kde. Headless machines: re-runs itself under xvfb-run.
#include "cli/neural_options.h"

#include <pcl_neural_sdf/evaluation/curvature_report.h>
#include <pcl_neural_sdf/evaluation/render.h>
#include <pcl_neural_sdf/evaluation/surface_distance.h>

#include <cstdio>
#include <cstdlib>
#include <unistd.h>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::cli;

namespace
{
std::vector<OptionDoc>
optionDocs ()
{
  return {{"-gt", true, "", "colour MESH by its distance to this reference mesh"},
          numberOption ("-scale", 2, "distance (mm) at the red end of the colour bar", 1e-6, 1e6),
          {"-title", true, "", "title text"},
          {"-size", true, "1000,800", "image size W,H"},
          numberOption ("-azimuth", 30, "camera azimuth, degrees", -360, 360),
          numberOption ("-elevation", 20, "camera elevation, degrees", -90, 90),
          {"-kde", true, "", "instead of a mesh: plot the densities of a pcl_mesh_curvature -kde CSV"},
          {"-h", false, "", "this help"}};
}

/** VTK's X render window aborts without a display: re-run under xvfb-run when one is installed. */
void
ensureDisplay (const CommandLine &command_line)
{
  const char *d = std::getenv ("DISPLAY");
  if ((d && *d) || std::getenv ("PNS_UNDER_XVFB"))
    return;
  if (::access ("/usr/bin/xvfb-run", X_OK) != 0)
    return;  // the library then reports the missing display as an error
  ::setenv ("PNS_UNDER_XVFB", "1", 1);
  std::vector<char *> args{const_cast<char *> ("xvfb-run"), const_cast<char *> ("-a")};
  for (const std::string &a : command_line.arguments ())
    args.push_back (const_cast<char *> (a.c_str ()));
  args.push_back (nullptr);
  ::execv ("/usr/bin/xvfb-run", args.data ());
}

int
run (const CommandLine &args)
{
  ensureDisplay (args);
  const auto &files = args.positional ();
  std::string gt, title, size = "1000,800", kde;
  RenderOptions o;
  args.get ("-gt", gt);
  args.get ("-scale", o.scalar_max);
  args.get ("-title", title);
  args.get ("-size", size);
  args.get ("-azimuth", o.azimuth);
  args.get ("-elevation", o.elevation);
  args.get ("-kde", kde);
  o.title = title;
  // Beyond 8192 pixels a side, X and OpenGL fail with a multi-line error block of their own.
  const std::vector<double> wh = numberList (size, "-size");
  if (wh.size () != 2 || !(wh[0] >= 16 && wh[0] <= 8192 && wh[1] >= 16 && wh[1] <= 8192) || wh[0] != int (wh[0]) ||
      wh[1] != int (wh[1]))
    throw ToolError ("option -size: W,H, whole numbers of pixels in [16, 8192], not '" + size + "'");
  o.width = int (wh[0]);
  o.height = int (wh[1]);
  if (!kde.empty ())
  {
    if (files.size () != 1)
      throw ToolError ("expected the output PNG (see -h)");
    checkWritable (files[0], {".png"});
    const CurvatureDensities d = readCurvatureDensityCsv (kde);
    std::vector<std::vector<double>> xs, ys;
    std::vector<std::string> labels;
    for (std::size_t i = 0; i < d.labels.size (); ++i)
    {
      if (d.labels[i] == "vertex")
        continue;  // per-vertex K has another scale; the plot compares radii
      labels.push_back ("r = " + d.labels[i]);
      xs.push_back (d.x[i]);
      ys.push_back (d.density[i]);
    }
    if (labels.empty ())
      throw ToolError (kde + ": no ball-radius densities");
    try
    {
      plotCurvesPng (files[0], labels, xs, ys, "Gaussian curvature density in the ball (unit-size mesh)", "density",
                     title.empty () ? "Gaussian curvature across radii" : title, o.width, o.height);
    }
    catch (const std::exception &e)
    {
      throw ToolError (e.what ());
    }
    std::fprintf (stderr, "Wrote %s\n", files[0].c_str ());
    return 0;
  }
  if (files.size () != 2)
    throw ToolError ("expected MESH and the output PNG (see -h)");
  checkWritable (files[1], {".png"});
  const pcl::PolygonMesh mesh = loadMesh (files[0]);
  Eigen::VectorXd scalars;
  if (!gt.empty ())
  {
    const pcl::PolygonMesh ref = loadMesh (gt);
    scalars = vertexDistances (mesh, ref);
    std::fprintf (stderr, "distance to %s: mean %.3f mm, max %.3f mm (colour scale 0 - %.3g mm)\n", gt.c_str (), scalars.mean (),
                  scalars.maxCoeff (), o.scalar_max);
  }
  try
  {
    renderMeshPng (files[1], mesh, scalars, o);
  }
  catch (const std::exception &e)
  {
    throw ToolError (e.what ());
  }
  std::fprintf (stderr, "Wrote %s\n", files[1].c_str ());
  return 0;
}
} // namespace

int
main (int argc, char **argv)
{
  const ToolHelp help{"Pictures: a mesh coloured by its distance to a reference, with a fixed, printed scale; or the\n"
                      "curvature densities across radii.",
                      {"MESH.{ply,stl,obj,vtk} out.png [-gt GT.ply] [options]",
                       "-kde curvature_kde.csv out.png"},
                      "Needs an X display; on a headless machine it re-runs itself under xvfb-run -a.",
                      optionDocs ()};
  return toolMain (argc, argv, "pcl_mesh_render", help, run);
}
