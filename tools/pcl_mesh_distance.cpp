// pcl_mesh_distance: surface distances between a reconstruction and a reference (CAD / ground truth) mesh.
#include "cli/evaluation_options.h"
#include "cli/neural_options.h"

#include <pcl_neural_sdf/evaluation/distance_colour.h>
#include <pcl_neural_sdf/evaluation/mesh_alignment.h>
#include <pcl_neural_sdf/evaluation/surface_distance.h>

#include <cstdio>
#include <sstream>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::cli;

namespace
{
std::vector<OptionDoc>
optionDocs ()
{
  std::vector<OptionDoc> docs = surfaceDistanceOptionDocs ();
  docs.insert (docs.end (), {
      {"-align", false, "off", "rigidly align PRED to GT first (ICP)"},
      {"-color", true, "", "write PRED as a PLY coloured by its distance to GT (blue 0 → red at -scale)"},
      numberOption ("-scale", 2, "distance (mm) shown red in -color", 1e-6, 1e6),
      {"-vtp", true, "", "write PRED as a VTP with a 'distance' point array, mm (3D Slicer, ParaView; also a third argument)"},
      spaceOptionDoc (),
      {"-table", true, "", "write the metrics as a CSV table (metric, mean, std, all_samples; 3D Slicer loads it as a table; also a fourth argument)"},
      {"-json", true, "", "write the metrics as JSON"},
      {"-h", false, "", "this help"},
  });
  return docs;
}

int
run (const CommandLine &args)
{
  const auto &files = args.positional ();
  if (files.size () < 2 || files.size () > 4)
    throw ToolError ("expected PRED and GT meshes, optionally the outputs PRED_DISTANCE.vtp and METRICS.csv (see -h)");
  const SurfaceDistanceOptions o = parseSurfaceDistanceOptions (args);
  std::string color, vtp = files.size () >= 3 ? files[2] : "", json_path, table = files.size () == 4 ? files[3] : "",
                     space = "none";
  double scale = 2.0;
  args.get ("-color", color);
  args.get ("-scale", scale);
  args.get ("-vtp", vtp);
  args.get ("-json", json_path);
  if (files.size () < 4)
    args.get ("-table", table);
  args.get ("-space", space);
  if ((files.size () >= 3 && args.has ("-vtp")) || (files.size () == 4 && args.has ("-table")))
    throw ToolError ("an output is given twice (as an argument and as -vtp or -table)");
  if (!color.empty ())
    checkWritable (color, {".ply"});
  if (!vtp.empty ())
    checkWritable (vtp, {".vtp"});
  if (!json_path.empty ())
    checkWritable (json_path, {".json"});
  if (!table.empty ())
    checkWritable (table, {".csv"});

  PhaseTimer timer;
  timer.start ("loading", "Loading meshes");
  pcl::PolygonMesh pred = loadMesh (files[0]);
  const pcl::PolygonMesh gt = loadMesh (files[1]);
  timer.stop (std::to_string (pred.polygons.size ()) + " and " + std::to_string (gt.polygons.size ()) + " triangles");
  if (args.has ("-align"))
  {
    timer.start ("aligning", "ICP alignment of PRED to GT");
    const MeshAlignment a = alignMeshes (pred, gt, o.seed);
    pred = transformMesh (pred, a.source_to_target);
    timer.stop (a.converged ? "converged" : "NOT converged");
  }
  timer.start ("distances", "Distances (" + std::to_string (o.samples) + " samples per mesh, " + std::to_string (o.repeats) + " repeats)");
  SurfaceDistanceReport r;
  try
  {
    r = compareSurfaces (pred, gt, o);
  }
  catch (const std::exception &e)
  {
    throw ToolError (e.what ());
  }
  timer.stop ();

  std::printf ("%-16s %12s %16s %12s\n", "metric (mm)", "mean", "std", "all samples");
  const std::pair<const char *, double SurfaceDistanceMetrics::*> rows[] = {
      {"CD-L1", &SurfaceDistanceMetrics::cd_l1},       {"CD-L2 (mm^2)", &SurfaceDistanceMetrics::cd_l2},
      {"sqrt CD-L2", &SurfaceDistanceMetrics::cd_l2_root}, {"HD", &SurfaceDistanceMetrics::hausdorff},
      {"HD95", &SurfaceDistanceMetrics::hd95},          {"AAD", &SurfaceDistanceMetrics::aad},
      {"accuracy", &SurfaceDistanceMetrics::accuracy},  {"completeness", &SurfaceDistanceMetrics::completeness},
      {"accuracy AAD", &SurfaceDistanceMetrics::accuracy_exact},
      {"completeness AAD", &SurfaceDistanceMetrics::completeness_exact}};
  Json mean, sd, all;
  std::ostringstream csv;
  csv << "metric,mean,std,all_samples\n";
  for (const auto &row : rows)
  {
    csv << row.first << "," << r.mean.*(row.second) << "," << r.stddev.*(row.second) << "," << r.full.*(row.second) << "\n";
    std::printf ("%-16s %12.4f %16.4f %12.4f\n", row.first, r.mean.*(row.second), r.stddev.*(row.second), r.full.*(row.second));
    mean.set (row.first, r.mean.*(row.second));
    sd.set (row.first, r.stddev.*(row.second));
    all.set (row.first, r.full.*(row.second));
  }
  if (!color.empty ())
  {
    const pcl::PolygonMesh out = colourByDistance (pred, r.pred_vertex_distance, scale);
    saveMesh (color, out, space);
    std::fprintf (stderr, "Wrote %s (colour scale: blue 0 mm -> green %.3g mm -> red >= %.3g mm)\n", color.c_str (), scale / 2, scale);
  }
  if (!vtp.empty ())
  {
    try
    {
      writeMeshWithScalars (vtp, pred, r.pred_vertex_distance, "distance", space);
    }
    catch (const std::exception &e)
    {
      throw ToolError (e.what ());
    }
    std::fprintf (stderr, "Wrote %s\n", vtp.c_str ());
  }
  if (!table.empty ())
    saveText (table, csv.str ());
  if (!json_path.empty ())
  {
    Json j;
    j.set ("tool", "pcl_mesh_distance").set ("pred", files[0]).set ("gt", files[1]).set ("samples", o.samples);
    j.set ("repeats", o.repeats).set ("keep_fraction", o.keep_fraction).set ("aligned", args.has ("-align"));
    j.set ("mean", mean).set ("std", sd).set ("all_samples", all);
    saveJson (json_path, j);
  }
  return 0;
}
} // namespace

int
main (int argc, char **argv)
{
  const ToolHelp help{"Surface distances between a predicted and a reference mesh, in the meshes' units (mm).",
                      {"PRED.{ply,stl,obj,vtk} GT.{ply,stl,obj,vtk} [PRED_DISTANCE.vtp [METRICS.csv]] [options]"},
                      "d(a,B) = min over b in B |a-b|, on points sampled uniformly by area (seeded).\n"
                      "  CD-L1 = (mean d(pred,GT) + mean d(GT,pred))/2     CD-L2 = (mean d^2 + mean d^2)/2 (and its root)\n"
                      "  HD = max of both directed maxima                   HD95 = max of both directed 95th percentiles\n"
                      "  AAD = mean over both directions of the exact point-to-triangle distance\n"
                      "  accuracy = mean d(pred,GT)                          completeness = mean d(GT,pred)\n"
                      "Reported as mean +- std over repeats keeping a random 80% of each side (the paper's protocol), and on\n"
                      "all samples.",
                      optionDocs (),
                      "Ultrasound.Surface reconstruction",
                      "Surface distance (pcl_mesh_distance)",
                      {{"pred", "Reconstruction", "the predicted mesh", "geometry", false, ".vtk,.ply,.stl,.obj"},
                       {"gt", "Reference", "the reference (ground truth or CAD) mesh, same frame and units", "geometry", false,
                        ".vtk,.ply,.stl,.obj"},
                       {"distance_model", "Distance-coloured model", "the reconstruction with a 'distance' point scalar (mm)",
                        "geometry", true, ".vtp"},
                       {"metrics", "Metrics table", "CD-L1, CD-L2, HD, HD95, AAD, accuracy, completeness (mm): mean, std, all samples",
                        "table", true, ".csv"}}};
  return toolMain (argc, argv, "pcl_mesh_distance", help, run);
}
