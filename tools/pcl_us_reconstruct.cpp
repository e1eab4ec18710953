// pcl_us_reconstruct: tracked mask sequence → volumetric point cloud (Eq. 1 + voxel grid) → mesh in mm.
#include "cli/freehand_input.h"

#include <pcl/console/print.h>

#include <cstdio>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::cli;

namespace
{
std::vector<OptionDoc>
optionDocs ()
{
  std::vector<OptionDoc> d{choiceOption ("-method", "neural", "neural (the paper) | neural_pull (baseline) | iso (ISO-surface)",
                                         {"neural", "neural_pull", "iso"})};
  for (const auto &v : isoSurfaceOptionDocs (false))  // -iso is the neural mesher's
    d.push_back (v);
  d.push_back (spaceOptionDoc ());
  d.push_back ({"-save_model", true, "", "neural: save the learned field (.nsdf)"});
  for (const auto &v : freehandOptionDocs ())
    d.push_back (v);
  for (const auto &v : neuralOptionDocs ())
    d.push_back (v);
  for (const auto &v : commonOptionDocs ())
    d.push_back (v);
  return d;
}

int
run (const CommandLine &args)
{
  if (args.has ("-v"))
    pcl::console::setVerbosityLevel (pcl::console::L_DEBUG);
  std::string method = "neural", json_path, save_model, space = "none";
  int progress_every = 100;
  FreehandReconstructionOptions options;
  args.get ("-method", method);
  args.get ("-json", json_path);
  args.get ("-save_model", save_model);
  args.get ("-progress", progress_every);
  options.iso = parseIsoSurfaceOptions (args, false, options.iso);
  args.get ("-space", space);
  if (method != "neural" && method != "neural_pull" && method != "iso")
    throw ToolError ("option -method: use neural, neural_pull or iso, not '" + method + "'");
  std::string preset;
  options.method = method == "iso" ? SurfaceMethod::iso : SurfaceMethod::neural;
  options.learner = parseNeuralOptions (args, method == "neural_pull" ? "neural_pull" : "auto", &preset, &options.learner_fallback);
  options.input = parseMaskSequenceOptions (args);
  options.voxels = parseVoxelisationOptions (args);

  const auto &files = args.positional ();
  if (files.size () != 2)
    throw ToolError ("expected an input sequence (or cloud) and an output mesh (see -h)");
  const std::string input = files[0], output = files[1];
  checkWritable (output, meshExtensions ());
  if (!json_path.empty ())
    checkWritable (json_path, {".json"});
  if (!save_model.empty ())
    checkWritable (save_model, {".nsdf"});
  const FreehandSideOutputs side = parseFreehandSideOutputs (args);

  PhaseTimer timer;
  FreehandReconstruction r;
  r.setOptions (options);
  r.setPhaseEvents (phasePrinter (timer));
  installInterruptHandler ();
  r.setProgressCallback (progressPrinter (), std::max (1, progress_every));
  r.loadInput (input);
  printWarnings (r.getReport ().warnings);
  pcl::PolygonMesh mesh;
  r.reconstruct (mesh);
  Json j;
  j.set ("tool", "pcl_us_reconstruct").set ("input", input).set ("output", output).set ("method", method);
  addFreehandJson (j, r);
  if (options.method == SurfaceMethod::iso)
  {
    const MeshTopology topo = reportMesh (mesh);
    Json counts, timings;
    addTopologyJson (counts, topo);
    for (const auto &kv : timer.phases ())
      timings.set (kv.first, kv.second);
    j.set ("timings", timings).set ("counts", counts);
  }
  else
  {
    const MeshTopology topo = reportReconstruction (r.getNeuralSurface (), mesh, args.has ("-grid_sweep_blur"));
    j.set ("settings", usedSettingsJson (r.getNeuralSurface (), preset));
    if (!save_model.empty ())
      r.getNeuralSurface ().getField ().save (save_model);
    addReconstructionJson (j, r.getNeuralSurface (), topo, timer);
  }
  timer.start ("saving", "Saving " + output);
  saveMesh (output, mesh, space);
  timer.stop ();
  saveFreehandOutputs (r, side);
  if (!json_path.empty ())
    saveJson (json_path, j);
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
