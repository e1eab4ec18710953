// pcl_mesh_curvature: Gaussian curvature per vertex and across radii (the paper's curvature statistics), as CSV.
#include "neural_options.h"

#include <pcl_neural_sdf/evaluation/gaussian_curvature.h>

#include <cstdio>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::tools;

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
run (int argc, char **argv)
{
  const auto docs = optionDocs ();
  rejectUnknown (argc, argv, docs);
  const auto files = positionalArguments (argc, argv, docs);
  if (files.size () != 1)
    throw ToolError ("expected one mesh (see -h)");
  std::string radii_s = "0.01,0.02,0.05,0.1", csv, kde, vcsv, json_path;
  parseValue (argc, argv, "-radii", radii_s);
  parseValue (argc, argv, "-csv", csv);
  parseValue (argc, argv, "-kde", kde);
  parseValue (argc, argv, "-vertex_csv", vcsv);
  parseValue (argc, argv, "-json", json_path);
  const std::vector<double> radii = numberList (radii_s, "-radii");
  if (radii.empty ())
    throw ToolError ("option -radii: comma-separated positive numbers expected");
  for (double x : radii)
    if (!(x > 0) || !(x <= 0.5))  // the mesh is scaled to a largest extent of 1: a larger ball holds most of it
      throw ToolError ("option -radii: radii must be in (0, 0.5] (the mesh scaled to unit size), not " + num (x));
  for (const auto &p : {csv, kde, vcsv})
    if (!p.empty ())
      checkWritable (p, {".csv"});
  if (!json_path.empty ())
    checkWritable (json_path, {".json"});
  const pcl::PolygonMesh mesh = loadMesh (files[0]);
  GaussianCurvature g;
  std::vector<Eigen::VectorXd> balls;
  try
  {
    g = computeGaussianCurvature (mesh);
    balls = ballCurvature (mesh, radii);
  }
  catch (const std::exception &e)
  {
    throw ToolError (files[0] + ": " + e.what ());
  }
  const MeshTopology t = computeMeshTopology (mesh);
  std::printf ("Gauss-Bonnet: sum of angle deficits %.6f = %.4f x 2pi (Euler characteristic %ld)\n", g.total_deficit,
               g.total_deficit / (2 * M_PI), t.euler_characteristic);
  std::ostringstream table, kdes;
  table << "radius,mean,median,q1,q3,iqr\n";
  kdes << "radius,x,density\n";
  std::printf ("%-10s %12s %12s %12s %12s\n", "radius", "mean", "median", "IQR", "(K per unit area)");
  Json summary;
  auto add = [&] (const std::string &label, const Eigen::VectorXd &values) {
    const DistributionSummary s = summarise (values);
    std::printf ("%-10s %12.5g %12.5g %12.5g\n", label.c_str (), s.mean, s.median, s.iqr);
    table << label << "," << s.mean << "," << s.median << "," << s.q1 << "," << s.q3 << "," << s.iqr << "\n";
    for (std::size_t k = 0; k < s.kde_x.size (); ++k)
      kdes << label << "," << s.kde_x[k] << "," << s.kde_density[k] << "\n";
    Json j;
    j.set ("mean", s.mean).set ("median", s.median).set ("q1", s.q1).set ("q3", s.q3).set ("iqr", s.iqr);
    summary.set (label, j);
  };
  add ("vertex", g.curvature);
  for (std::size_t i = 0; i < radii.size (); ++i)
  {
    std::ostringstream l;
    l << radii[i];
    add (l.str (), balls[i]);
  }
  if (!csv.empty ())
    saveText (csv, table.str ());
  if (!kde.empty ())
    saveText (kde, kdes.str ());
  if (!vcsv.empty ())
  {
    const auto &v = g.vertices;  // the welded mesh's (what the values index), not the file's
    std::ostringstream o;
    o << "x,y,z,angle_deficit,mixed_area,K\n";
    for (std::size_t i = 0; i < v.size (); ++i)
      o << v[i].x << "," << v[i].y << "," << v[i].z << "," << g.angle_deficit[i] << "," << g.mixed_area[i] << ","
        << g.curvature[i] << "\n";
    saveText (vcsv, o.str ());
  }
  if (!json_path.empty ())
  {
    Json j;
    j.set ("tool", "pcl_mesh_curvature").set ("mesh", files[0]).set ("total_angle_deficit", g.total_deficit);
    j.set ("euler_characteristic", t.euler_characteristic).set ("summary", summary);
    saveJson (json_path, j);
  }
  return 0;
}
} // namespace

int
main (int argc, char **argv)
{
  const ToolHelp help{"Gaussian curvature (SPEC §6): per vertex, the angle deficit (2pi - sum of angles; pi - sum on the\n"
                      "boundary) over the mixed Voronoi area; across radii, the integral of K in a ball of radius r on the\n"
                      "mesh scaled to unit size, divided by pi r^2. Prints mean, median and IQR; writes CSVs.",
                      {"MESH.{ply,stl,obj,vtk} [options]"},
                      "",
                      optionDocs ()};
  return toolMain (argc, argv, "pcl_mesh_curvature", help, run);
}
