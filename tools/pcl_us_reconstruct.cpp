// pcl_us_reconstruct: tracked mask sequence → volumetric point cloud (Eq. 1 + voxel grid) → mesh in mm.
#include "cli/freehand_input.h"
#include "cli/option_table.h"

#include <pcl_neural_sdf/reconstruction/pose_refinement.h>

#include <pcl/console/print.h>

#include <cstdio>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::cli;

namespace
{
const OptionTable<PoseRefinementOptions> &
refinementTable ()
{
  using P = PoseRefinementOptions;
  static const OptionTable<P> t = [] {
    OptionTable<P> r;
    r.number ("-refine_rounds", &P::rounds, "refine: surface -> fit rounds at most", 1, 1000, "")
        .number ("-refine_position_sigma", &P::position_sigma_mm, "refine: prior std of a frame's position correction, mm (-1: the jitter the pose smoothing removed)", -1, 1e3, "")
        .number ("-refine_rotation_sigma", &P::rotation_sigma_deg, "refine: prior std of a frame's rotation correction, degrees (-1: the smoothing's)", -1, 90, "")
        .number ("-refine_step_mm", &P::step_sigma_mm, "refine: prior std of the position correction's change between frames, mm (-1: a fifth of its prior)", -1, 1e3, "")
        .number ("-refine_step_deg", &P::step_sigma_deg, "refine: prior std of the rotation correction's change between frames, degrees (-1: a fifth of its prior)", -1, 90, "")
        .number ("-refine_boundary_sigma", &P::boundary_sigma_mm, "refine: noise of the mask boundary, mm (the data term's scale)", 1e-4, 1e3, "")
        .number ("-refine_min_improvement", &P::min_improvement, "refine: a round counts if the boundaries' mean distance to the surface falls by this fraction", 0, 0.99, "")
        .number ("-refine_min_total", &P::min_total_improvement, "refine: the refined poses are kept if the boundaries' mean distance to the surface fell by this fraction overall", 0, 0.99, "")
        .number ("-refine_closing", &P::hole_radius, "refine: morphological closing of the rounds' surfaces, voxels (-1: 0 for several views, 1 for one sweep)", -1, 100, "")
        .number ("-refine_sigma", &P::sigma, "refine: Gaussian smoothing of the rounds' surfaces, voxels", 0, 100, "")
        .number ("-refine_voxel", &P::voxel_mm, "refine: voxel size of the rounds' surfaces, mm", 0.01, 100, "")
        .number ("-refine_icp", &P::icp_iterations, "refine: closest-point renewals per round", 1, 100, "")
        .number ("-refine_max_points", &P::max_points, "refine: mask-boundary points in the fit (a seeded random subset)", 10, 1e8, "")
        .flag ("-refine_calibration", &P::refine_calibration, true, "refine: also one correction of ImageToProbe common to all frames (observable from views in several directions), put into the poses")
        .number ("-refine_calibration_mm", &P::calibration_sigma_mm, "refine: prior std of the ImageToProbe correction's translation, mm", 1e-4, 1e3, "")
        .number ("-refine_calibration_deg", &P::calibration_sigma_deg, "refine: prior std of the ImageToProbe correction's rotation, degrees", 1e-4, 90, "");
    return r;
  }();
  return t;
}

std::vector<OptionDoc>
optionDocs ()
{
  std::vector<OptionDoc> d{choiceOption ("-method", "neural", "neural (the paper) | neural_pull (baseline) | iso (ISO-surface)",
                                         {"neural", "neural_pull", "iso"})};
  for (const auto &v : isoSurfaceOptionDocs (false))  // -iso is the neural mesher's
    d.push_back (v);
  d.push_back (spaceOptionDoc ());
  d.push_back ({"-save_model", true, "", "neural: save the learned field (.nsdf)"});
  d.push_back (choiceOption ("-refine_poses", "auto",
                             "refine the frames' poses with the surface before the reconstruction (the sweep corrects its "
                             "tracking): auto = where the sequence holds views from several directions (a single sweep "
                             "gains nothing) | on | off",
                             {"auto", "on", "off"}));
  for (const auto &v : refinementTable ().docs (PoseRefinementOptions ()))
    d.push_back (v);
  d.push_back ({"-save_sequence", true, "", "write the sequence with the poses Eq. 1 used (smoothed, and refined with "
                                            "-refine_poses) as a PLUS sequence (.mha, .nrrd)"});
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
  std::string refine_mode = "auto";
  args.get ("-refine_poses", refine_mode);
  if (refine_mode != "auto" && refine_mode != "on" && refine_mode != "off")
    throw ToolError ("option -refine_poses: use auto, on or off, not '" + refine_mode + "'");
  PoseRefinementOptions refinement;
  refinementTable ().parse (args, refinement);
  refinement.only_several_views = refine_mode == "auto";
  std::string save_sequence;
  args.get ("-save_sequence", save_sequence);
  if (!save_sequence.empty ())
    checkWritable (save_sequence, {".mha", ".nrrd"});
  const std::string ext = lowerExtension (input);
  const bool sequence_input = ext == ".mha" || ext == ".nrrd";
  if (((args.has ("-refine_poses") && refine_mode != "off") || !save_sequence.empty ()) && !sequence_input)
    throw ToolError ("-refine_poses and -save_sequence need a tracked sequence (.mha, .nrrd), not '" + input + "'");
  const bool refine = sequence_input && refine_mode != "off";

  PhaseTimer timer;
  FreehandReconstruction r;
  options.keep_images = !save_sequence.empty ();  // nothing else after Eq. 1 reads a pixel
  r.setOptions (options);
  r.setPhaseEvents (phasePrinter (timer));
  installInterruptHandler ();
  r.setProgressCallback (progressPrinter (), std::max (1, progress_every));
  Json refinement_json;
  if (refine || !save_sequence.empty ())
  {
    MaskSequence ms = loadMaskSequence (args, input, timer);
    if (refine)
    {
      timer.start ("refining_poses", "Refining the poses with the surface");
      const PoseRefinementResult pr = refineSweepPoses (ms, refinement, [] { return !interrupted (); });
      const Eigen::Matrix4d i2p = ms.mapper.getImageToProbe ();
      const PoseError before = poseErrorAgainst (ms.sequence, i2p);  // simulated sweeps carry their true poses
      applyPoseCorrections (ms, pr);
      const PoseError after = poseErrorAgainst (ms.sequence, i2p);
      timer.stop (poseRefinementSummary (pr));
      if (after.frames > 0 && (pr.refined || refine_mode == "on"))
        std::fprintf (stderr, "  image corners off the true poses (TrueProbeToTracker, RMS): %.4g -> %.4g mm; "
                              "after the best rigid motion of the sequence %.4g -> %.4g mm\n",
                      before.rms_corner_mm, after.rms_corner_mm, before.nonrigid_rms_corner_mm, after.nonrigid_rms_corner_mm);
      if (!pr.note.empty () && !(refine_mode == "auto" && pr.coherence >= 0.9))  // auto on one sweep: as asked
        printWarnings ({input + ": pose refinement: " + pr.note});
      refinement_json = poseRefinementJson (pr, before, after);
    }
    r.setInputSequence (std::move (ms));
  }
  else
    r.loadInput (input);
  printWarnings (r.getReport ().warnings);
  pcl::PolygonMesh mesh;
  r.reconstruct (mesh);
  Json j;
  j.set ("tool", "pcl_us_reconstruct").set ("input", input).set ("output", output).set ("method", method);
  addFreehandJson (j, r);
  if (refine)
    j.set ("pose_refinement", refinement_json);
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
  if (!save_sequence.empty ())
    writeTrackedSequence (save_sequence, r.getSequence ()->sequence);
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
