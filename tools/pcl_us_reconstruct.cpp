// pcl_us_reconstruct: tracked mask sequence → volumetric point cloud (Eq. 1 + voxel grid) → mesh in mm.
#include "freehand_input.h"

#include <pcl_neural_sdf/meshing/iso_surface.h>

#include <pcl/console/print.h>

#include <cstdio>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::tools;

namespace
{
std::vector<OptionDoc>
optionDocs ()
{
  std::vector<OptionDoc> d{choiceOption ("-method", "neural", "neural (the paper) | neural_pull (baseline) | iso (ISO-surface)",
                                         {"neural", "neural_pull", "iso"}),
                           integerOption ("-hole_radius", 1, "iso: morphological closing radius, voxels", 0, 50),
                           numberOption ("-sigma", 1, "iso: Gaussian smoothing, voxels (0 = off)", 0, 50),
                           spaceOptionDoc (),
                           {"-save_model", true, "", "neural: save the learned field (.nsdf)"}};
  for (const auto &v : freehandOptionDocs ())
    d.push_back (v);
  for (const auto &v : neuralOptionDocs ())
    d.push_back (v);
  for (const auto &v : commonOptionDocs ())
    d.push_back (v);
  return d;
}

int
run (int argc, char **argv)
{
  const auto docs = optionDocs ();
  rejectUnknown (argc, argv, docs);
  if (hasSwitch (argc, argv, "-v"))
    pcl::console::setVerbosityLevel (pcl::console::L_DEBUG);
  std::string method = "neural", json_path, save_model;
  int progress_every = 100, hole_radius = 1;
  double sigma = 1.0;
  parseValue (argc, argv, "-method", method);
  parseValue (argc, argv, "-json", json_path);
  parseValue (argc, argv, "-save_model", save_model);
  parseValue (argc, argv, "-progress", progress_every);
  parseValue (argc, argv, "-hole_radius", hole_radius);
  parseValue (argc, argv, "-sigma", sigma);
  std::string space = "none";
  parseValue (argc, argv, "-space", space);
  if (method != "neural" && method != "neural_pull" && method != "iso")
    throw ToolError ("option -method: use neural, neural_pull or iso, not '" + method + "'");
  std::string preset;
  const NeuralSdfOptions options = parseNeuralOptions (argc, argv, method == "neural_pull" ? "neural_pull" : "auto", &preset);

  const auto files = positionalArguments (argc, argv, docs);
  if (files.size () != 2)
    throw ToolError ("expected an input sequence (or cloud) and an output mesh (see -h)");
  const std::string input = files[0], output = files[1];
  checkWritable (output, meshExtensions ());
  if (!json_path.empty ())
    checkWritable (json_path, {".json"});
  if (!save_model.empty ())
    checkWritable (save_model, {".nsdf"});

  PhaseTimer timer;
  const FreehandInput in = loadFreehandInput (argc, argv, input, timer);
  pcl::PolygonMesh mesh;
  MeshTopology topo;
  Json j;
  j.set ("tool", "pcl_us_reconstruct").set ("input", input).set ("output", output).set ("method", method);
  addFreehandJson (j, in, argc, argv);
  if (method == "iso")
  {
    OccupancyIsoSurface iso;
    iso.setHoleFillingRadius (hole_radius);
    iso.setGaussianSigma (sigma);
    timer.start ("meshing", "ISO-surface (closing " + std::to_string (hole_radius) + ", sigma " + std::to_string (sigma) + ")");
    try
    {
      iso.reconstruct (in.volume, mesh);
    }
    catch (const std::exception &e)
    {
      throw ToolError (input + ": " + e.what ());
    }
    timer.stop ();
    topo = reportMesh (mesh);
    Json counts, timings;
    addTopologyJson (counts, topo);
    for (const auto &kv : timer.phases ())
      timings.set (kv.first, kv.second);
    j.set ("timings", timings).set ("counts", counts);
  }
  else
  {
    pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
    nis.setOptions (options);
    installInterruptHandler ();
    nis.setProgressCallback (progressPrinter (), std::max (1, progress_every));
    nis.setInputCloud (in.voxels);
    timer.start ("reconstruction", "Reconstructing (sampling, training, meshing)\n");
    try
    {
      nis.reconstruct (mesh);
    }
    catch (const std::exception &e)
    {
      throw ToolError (input + ": " + e.what ());
    }
    timer.stop ();
    topo = reportReconstruction (nis, mesh);
    j.set ("settings", settingsJson (options, preset));
    if (!save_model.empty ())
    {
      try
      {
        nis.getField ().save (save_model);
      }
      catch (const std::exception &e)
      {
        throw ToolError (e.what ());
      }
    }
    addReconstructionJson (j, nis, topo, timer);
  }
  timer.start ("saving", "Saving " + output);
  saveMesh (output, mesh, space);
  timer.stop ();
  saveFreehandOutputs (in);
  if (!json_path.empty ())
  {
    saveJson (json_path, j);
  }
  return 0;
}
} // namespace

int
main (int argc, char **argv)
{
  const ToolHelp help{"Freehand 3D ultrasound surface reconstruction: tracked masks -> Eq. 1 -> voxel grid -> mesh (mm).",
                      {"sequence.{igs.mha,seq.nrrd,...} -config cfg.xml output.{ply,stl,obj,vtk} [options]",
                       "cloud.{pcd,ply,xyz} output.ply [options]"},
                      "The mesh is written in the Tracker frame (or Reference with -frame reference), in mm.\n"
                      "Frames whose ProbeToTracker (or ReferenceToTracker) is INVALID are skipped and counted.",
                      optionDocs (),
                      "Ultrasound.Surface reconstruction",
                      "Neural surface reconstruction (pcl_us_reconstruct)",
                      {{"sequence", "Tracked sequence", "PLUS tracked sequence of masks (.igs.mha, .seq.nrrd, ...) or a point cloud",
                        "file", false, ".mha,.nrrd,.pcd,.ply,.xyz"},
                       {"model", "Surface model", "the reconstructed surface, in the tracker (or reference) frame, mm", "geometry",
                        true, ".vtk,.ply,.stl,.obj"}}};
  return toolMain (argc, argv, "pcl_us_reconstruct", help, run);
}
