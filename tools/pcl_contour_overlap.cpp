// pcl_contour_overlap: IoU / Dice of a mesh's cross-sections against the masks of a tracked sequence.
#include "cli/freehand_input.h"

#include <pcl_neural_sdf/evaluation/contour_overlap.h>

#include <cstdio>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::cli;

namespace
{
std::vector<OptionDoc>
optionDocs ()
{
  auto d = maskSequenceOptionDocs ();
  d.insert (d.end (), {{"-csv", true, "", "per frame: frame, mesh pixels, mask pixels, intersection, IoU, Dice"},
                       {"-json", true, "", "write the result as JSON"},
                       {"-h", false, "", "this help"}});
  return d;
}

int
run (const CommandLine &args)
{
  const auto &files = args.positional ();
  if (files.size () != 2)
    throw ToolError ("expected a mesh and a tracked sequence (see -h)");
  std::string csv, json_path;
  args.get ("-csv", csv);
  args.get ("-json", json_path);
  if (!csv.empty ())
    checkWritable (csv, {".csv"});
  if (!json_path.empty ())
    checkWritable (json_path, {".json"});
  const pcl::PolygonMesh mesh = loadMesh (files[0]);
  PhaseTimer timer;
  MaskSequence ms = loadMaskSequence (args, files[1], timer);
  const TrackedSequence &seq = ms.sequence;
  MaskToPointCloud &m = ms.mapper;
  const int skip = m.getFrameInterval ();
  TrackedSequence used = seq;
  if (skip > 1)
  {
    used.frames.clear ();
    for (std::size_t i = 0; i < seq.frames.size (); i += skip)
      used.frames.push_back (seq.frames[i]);
    m.setFrameInterval (1);
  }
  ContourOverlapReport r;
  try
  {
    r = contourOverlap (mesh, used, m);
  }
  catch (const std::exception &e)
  {
    throw ToolError (files[0] + ": " + e.what ());
  }
  std::printf ("frames compared: %zu\nIoU  (all pixels) %.4f   mean per frame %.4f\nDice (all pixels) %.4f   mean per frame %.4f\n",
               r.frames.size (), r.iou, r.mean_iou, r.dice, r.mean_dice);
  if (!csv.empty ())
  {
    std::ostringstream o;
    o << "frame,mesh_pixels,mask_pixels,intersection,iou,dice\n";
    for (const auto &f : r.frames)
      o << f.frame * std::size_t (skip) << "," << f.mesh_pixels << "," << f.mask_pixels << "," << f.intersection << ","
        << f.iou << "," << f.dice << "\n";
    saveText (csv, o.str ());
  }
  if (!json_path.empty ())
  {
    Json j;
    j.set ("tool", "pcl_contour_overlap").set ("mesh", files[0]).set ("sequence", files[1]);
    j.set ("frames", r.frames.size ()).set ("iou", r.iou).set ("dice", r.dice).set ("mean_iou", r.mean_iou).set ("mean_dice", r.mean_dice);
    saveJson (json_path, j);
  }
  return 0;
}
} // namespace

int
main (int argc, char **argv)
{
  const ToolHelp help{"Contour overlap: each frame's image plane cuts the mesh; the contour is filled and rasterised on the\n"
                      "frame's pixel grid (pixel centres, even-odd rule) and compared with the frame's mask:\n"
                      "IoU = |A and B| / |A or B|, Dice = 2|A and B| / (|A| + |B|), per frame and over all pixels.",
                      {"MESH.{ply,stl,obj,vtk} SEQUENCE.{igs.mha,...} [-config cfg.xml] [options]"},
                      "",
                      optionDocs ()};
  return toolMain (argc, argv, "pcl_contour_overlap", help, run);
}
