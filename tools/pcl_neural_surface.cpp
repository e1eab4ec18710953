// pcl_neural_surface: point cloud → learned SDF → watertight mesh in the input's frame.
#include "cli/neural_options.h"

#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/surface/neural_implicit_surface.h>

#include <pcl/console/print.h>

#include <cstdio>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::cli;

namespace
{
std::vector<OptionDoc>
optionDocs ()
{
  auto d = neuralOptionDocs ();
  d.push_back ({"-save_model", true, "", "save the learned field (.nsdf) for re-meshing"});
  d.push_back ({"-load_model", true, "", "load a field instead of training (input cloud optional)"});
  d.push_back ({"-ignore_normals", false, "off", "do not use the input's normals (PCD normal_x.., PLY nx.., xyz with 6 columns)"});
  for (const auto &c : commonOptionDocs ())
    d.push_back (c);
  return d;
}

int
run (const CommandLine &args)
{
  if (args.has ("-v"))
    pcl::console::setVerbosityLevel (pcl::console::L_DEBUG);

  std::string preset, save_model, load_model, json_path;
  std::optional<SdfOptions> fallback;
  const SdfOptions options = parseNeuralOptions (args, "auto", &preset, &fallback);
  int progress_every = 100;
  args.get ("-save_model", save_model);
  args.get ("-load_model", load_model);
  args.get ("-json", json_path);
  args.get ("-progress", progress_every);

  const auto &files = args.positional ();
  std::string input, output;
  if (files.size () == 2)
  {
    input = files[0];
    output = files[1];
  }
  else if (files.size () == 1 && !load_model.empty ())
    output = files[0];
  else
    throw ToolError ("expected an input cloud and an output mesh (see -h)");

  checkWritable (output, meshExtensions ());
  if (!save_model.empty ())
    checkWritable (save_model, {".nsdf"});
  if (!json_path.empty ())
    checkWritable (json_path, {".json"});

  PhaseTimer timer;
  pcl::PointCloud<pcl::PointNormal>::Ptr cloud (new pcl::PointCloud<pcl::PointNormal>);
  bool has_normals = false;
  if (!input.empty ())
  {
    timer.start ("loading", "Loading " + input);
    cloud = loadPointCloudWithNormals (input, has_normals);
    timer.stop (std::to_string (cloud->size ()) + " points" + (has_normals ? " with normals" : ""));
  }

  // The file's normals, where it has them, give the grid its sign on an open scan (NeuralImplicitSurface).
  pcl::NeuralImplicitSurface<pcl::PointNormal> nis;
  nis.setOptions (options);
  nis.setUseNormals (has_normals && !args.has ("-ignore_normals"));
  if (fallback)
    nis.setFallbackOptions (*fallback);
  if (!load_model.empty ())
  {
    timer.start ("loading_field", "Loading field " + load_model);
    try
    {
      nis.setField (SdfField::load (load_model, options.device));
    }
    catch (const std::exception &e)
    {
      throw ToolError (e.what ());
    }
    nis.setTrainingEnabled (false);
    timer.stop ();
  }

  installInterruptHandler ();
  nis.setProgressCallback (progressPrinter (), std::max (1, progress_every));
  pcl::PolygonMesh mesh;
  nis.setInputCloud (cloud);
  timer.start ("reconstruction", nis.getTrainingEnabled () ? "Reconstructing (sampling, training, meshing)\n" : "Meshing");
  try
  {
    nis.reconstruct (mesh);
  }
  catch (const std::exception &e)
  {
    throw ToolError ((input.empty () ? std::string ("") : input + ": ") + e.what ());
  }
  timer.stop ();
  const MeshTopology topo = reportReconstruction (nis, mesh, args.has ("-grid_sweep_blur"));

  timer.start ("saving", "Saving " + output);
  saveMesh (output, mesh);
  timer.stop ();
  if (!save_model.empty ())
  {
    timer.start ("saving_field", "Saving field " + save_model);
    try
    {
      nis.getField ().save (save_model);
    }
    catch (const std::exception &e)
    {
      throw ToolError (e.what ());
    }
    timer.stop ();
  }
  if (!json_path.empty ())
  {
    Json j;
    j.set ("tool", "pcl_neural_surface").set ("input", input).set ("output", output);
    j.set ("settings", usedSettingsJson (nis, preset));
    addReconstructionJson (j, nis, topo, timer);
    saveJson (json_path, j);
  }
  return 0;
}
} // namespace

int
main (int argc, char **argv)
{
  const ToolHelp help{"Implicit surface reconstruction of a point cloud by a learned SDF: on a CPU a grid field (pull loss + SCC),\n"
                      "on CUDA the reference network (pull loss + SCC + on-surface adversarial constraint); -preset.",
                      {"input.{pcd,ply,xyz} output.{ply,stl,obj,vtk} [options]",
                       "-load_model field.nsdf output.{ply,stl,obj,vtk} [-resolution N] [-iso F]"},
                      "The mesh is written in the input cloud's frame and units. Ctrl-C stops training and still writes\n"
                      "the mesh of the field learned so far.",
                      optionDocs ()};
  return toolMain (argc, argv, "pcl_neural_surface", help, run);
}
