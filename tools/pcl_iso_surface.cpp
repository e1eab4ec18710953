// pcl_iso_surface: the ISO-surface baseline — voxel occupancy → closing → Gaussian → marching cubes (mm).
#include "cli/freehand_input.h"

#include <cstdio>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::cli;

namespace
{
std::vector<OptionDoc>
optionDocs ()
{
  std::vector<OptionDoc> d = isoSurfaceOptionDocs (true);
  d.push_back (spaceOptionDoc ());
  for (const auto &v : freehandOptionDocs ())
    d.push_back (v);
  for (const auto &v : commonOptionDocs ())
    if (v.name != "-progress")
      d.push_back (v);
  return d;
}

int
run (const CommandLine &args)
{
  FreehandReconstructionOptions options = FreehandReconstructionOptions::preset ("iso");
  std::string json_path, space = "none";
  options.iso = parseIsoSurfaceOptions (args, true, options.iso);
  args.get ("-space", space);
  args.get ("-json", json_path);
  options.input = parseMaskSequenceOptions (args);
  options.voxels = parseVoxelisationOptions (args);
  const auto &files = args.positional ();
  if (files.size () != 2)
    throw ToolError ("expected an input sequence (or cloud) and an output mesh (see -h)");
  checkWritable (files[1], meshExtensions ());
  if (!json_path.empty ())
    checkWritable (json_path, {".json"});
  const FreehandSideOutputs side = parseFreehandSideOutputs (args);
  PhaseTimer timer;
  FreehandReconstruction r;
  r.setOptions (options);
  r.setPhaseEvents (phasePrinter (timer));
  r.loadInput (files[0]);
  printWarnings (r.getReport ().warnings);
  pcl::PolygonMesh mesh;
  r.reconstruct (mesh);
  const MeshTopology topo = reportMesh (mesh);
  timer.start ("saving", "Saving " + files[1]);
  saveMesh (files[1], mesh, space);
  timer.stop ();
  saveFreehandOutputs (r, side);
  if (!json_path.empty ())
  {
    Json j, counts, timings;
    j.set ("tool", "pcl_iso_surface").set ("input", files[0]).set ("output", files[1]);
    addFreehandJson (j, r);
    addTopologyJson (counts, topo);
    for (const auto &kv : timer.phases ())
      timings.set (kv.first, kv.second);
    j.set ("timings", timings).set ("counts", counts);
    saveJson (json_path, j);
  }
  return 0;
}
} // namespace

int
main (int argc, char **argv)
{
  const ToolHelp help{"ISO-surface baseline: voxel occupancy -> closing -> Gaussian smoothing -> marching cubes.",
                      {"sequence.igs.mha -config cfg.xml output.ply [options]",
                       "cloud.{pcd,ply,xyz} output.ply [options]"},
                      "",
                      optionDocs (),
                      "Ultrasound.Surface reconstruction",
                      "ISO-surface reconstruction (pcl_iso_surface)",
                      {{"sequence", "Tracked sequence", "PLUS tracked sequence of masks (.igs.mha, .seq.nrrd, ...) or a point cloud",
                        "file", false, ".mha,.nrrd,.pcd,.ply,.xyz"},
                       {"model", "Surface model", "the ISO-surface, in the tracker (or reference) frame, mm", "geometry", true,
                        ".vtk,.ply,.stl,.obj"}}};
  return toolMain (argc, argv, "pcl_iso_surface", help, run);
}
