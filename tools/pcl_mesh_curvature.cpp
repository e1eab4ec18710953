// pcl_mesh_curvature: Gaussian curvature per vertex and across radii (the paper's curvature statistics), as CSV.
#include "cli/neural_options.h"

#include <pcl_neural_sdf/evaluation/curvature_report.h>

#include <cstdio>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::cli;

namespace
{
std::vector<OptionDoc>
optionDocs ()
{
  return {{"-radii", true, "0.01,0.02,0.05,0.1", "ball radii on the mesh scaled to unit size (largest extent 1)"},
          {"-csv", true, "", "per radius: mean, median, q1, q3, IQR (and 'vertex' = the per-vertex K)"},
          {"-kde", true, "", "kernel density estimates: radius, x, density"},
          {"-vertex_csv", true, "", "per vertex: x, y, z, angle deficit, mixed area, K"},
          {"-json", true, "", "write the summary as JSON"},
          {"-h", false, "", "this help"}};
}

int
run (const CommandLine &args)
{
  const auto &files = args.positional ();
  if (files.size () != 1)
    throw ToolError ("expected one mesh (see -h)");
  std::string radii_s = "0.01,0.02,0.05,0.1", csv, kde, vcsv, json_path;
  args.get ("-radii", radii_s);
  args.get ("-csv", csv);
  args.get ("-kde", kde);
  args.get ("-vertex_csv", vcsv);
  args.get ("-json", json_path);
  const std::vector<double> radii = numberList (radii_s, "-radii");
  try
  {
    checkBallRadii (radii);
  }
  catch (const std::invalid_argument &e)
  {
    throw ToolError (std::string ("option -radii: ") + e.what ());
  }
  for (const auto &p : {csv, kde, vcsv})
    if (!p.empty ())
      checkWritable (p, {".csv"});
  if (!json_path.empty ())
    checkWritable (json_path, {".json"});
  const pcl::PolygonMesh mesh = loadMesh (files[0]);
  CurvatureReport r;
  try
  {
    r = curvatureReport (mesh, radii);
  }
  catch (const std::invalid_argument &e)
  {
    throw ToolError (files[0] + ": " + e.what ());
  }
  std::printf ("Gauss-Bonnet: sum of angle deficits %.6f = %.4f x 2pi (Euler characteristic %ld)\n", r.vertex.total_deficit,
               r.vertex.total_deficit / (2 * M_PI), r.euler_characteristic);
  std::printf ("%-10s %12s %12s %12s %12s\n", "radius", "mean", "median", "IQR", "(K per unit area)");
  for (std::size_t i = 0; i < r.labels.size (); ++i)
    std::printf ("%-10s %12.5g %12.5g %12.5g\n", r.labels[i].c_str (), r.summaries[i].mean, r.summaries[i].median,
                 r.summaries[i].iqr);
  if (!csv.empty ())
    saveText (csv, curvatureSummaryCsv (r));
  if (!kde.empty ())
    saveText (kde, curvatureDensityCsv (r));
  if (!vcsv.empty ())
    saveText (vcsv, vertexCurvatureCsv (r));
  if (!json_path.empty ())
  {
    Json j;
    j.set ("tool", "pcl_mesh_curvature").set ("mesh", files[0]).set ("total_angle_deficit", r.vertex.total_deficit);
    j.set ("euler_characteristic", r.euler_characteristic).set ("summary", curvatureSummaryJson (r));
    saveJson (json_path, j);
  }
  return 0;
}
} // namespace

int
main (int argc, char **argv)
{
  const ToolHelp help{"Gaussian curvature: per vertex, the angle deficit (2pi - sum of angles; pi - sum on the\n"
                      "boundary) over the mixed Voronoi area; across radii, the integral of K in a ball of radius r on the\n"
                      "mesh scaled to unit size, divided by pi r^2. Prints mean, median and IQR; writes CSVs.",
                      {"MESH.{ply,stl,obj,vtk} [options]"},
                      "",
                      optionDocs ()};
  return toolMain (argc, argv, "pcl_mesh_curvature", help, run);
}
