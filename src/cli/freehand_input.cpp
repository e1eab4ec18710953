#include "cli/freehand_input.h"
#include "cli/option_table.h"

#include <cmath>
#include <cstdio>

namespace pcl_neural_sdf
{
namespace cli
{
namespace
{
const OptionTable<MaskSequenceOptions> &
maskTable ()
{
  using O = MaskSequenceOptions;
  static const OptionTable<O> t = [] {
    OptionTable<O> t;
    t.text ("-config", &O::config_file, "PLUS device-set config holding <Transform From=\"Image\" To=\"Probe\">", "")
        .choice ("-frame", &O::frame, "tracker | reference: the frame of the output (Eq. 1)",
                 {{"tracker", MaskToPointCloud::Frame::Tracker}, {"reference", MaskToPointCloud::Frame::Reference}}, "")
        .number ("-skip", &O::frame_interval, "use every N-th frame", 1, 1e6, "")
        .list ("-clip", &O::clip, "x0,y0,w,h: only pixels in this rectangle")
        .list ("-fan", &O::fan, "ax,ay,rmin,rmax,amin,amax: convex-probe fan (apex and radii in pixels, angles in degrees from +y)")
        .list ("-labels", &O::labels, "comma-separated mask values that are the object (default: any non-zero; a sequence of more than 16 grey levels, an intensity image, is refused without -labels or -threshold)")
        .number ("-threshold", &O::threshold, "pixels >= T are the object, for masks saved as soft probabilities or intensities (0 = off; on a B-mode image it selects bright tissue and speckle, not an organ)", 0, 255, "threshold")
        .number ("-pose_smoothing", &O::pose_smoothing, "Savitzky-Golay smoothing of the tracked poses, valid frames each side (0 = off, -1 = chosen per sequence by cross-validation, 1-30 for the translation and for the rotation apart; N = both N; docs/method.md)", -1, 1e6, "");
    return t;
  }();
  return t;
}

const OptionTable<VoxelisationOptions> &
voxelTable ()
{
  using O = VoxelisationOptions;
  constexpr double inf = std::numeric_limits<double>::infinity ();
  static const OptionTable<O> t = [] {
    OptionTable<O> t;
    t.number ("-grid", &O::voxel_size, "voxel size in mm (paper Table V: 0.5 EM tracker, 0.1 optical, 0.2 carotid)", 0.01, 100, "")
        .custom ({"-grid_origin", true, "0,0,0", "fixed origin of the voxel grid, mm (-occupancy union only)", ValueType::text, -inf, inf, {}, true},
                 [] (const CommandLine &args, O &o) {
                   std::string v;
                   args.get ("-grid_origin", v);
                   if (v.empty ())
                     return;
                   const auto g = numberList (v, "-grid_origin");
                   if (g.size () != 3)
                     throw ToolError ("option -grid_origin needs 3 numbers");
                   o.grid_origin = Eigen::Vector3d (g[0], g[1], g[2]);
                 })
        .number ("-min_count", &O::min_count, "voxels with fewer points are dropped (speckle; -occupancy union only)", 1, 1e9, "", true)
        .number ("-min_component", &O::min_component, "occupied 26-connected pieces of fewer voxels are dropped (speckle blobs; 0 = keep all)", 0, 1e9, "min_component_voxels")
        .flag ("-spc", &O::boundary_only, true, "keep boundary voxels only (surface point cloud) instead of all (volumetric)", "surface_point_cloud")
        .custom ({"-occupancy", true, "majority (sequences), union (clouds)", "union (a voxel is occupied when -min_count mask points fall in it) | majority (when more than half of the pixels that fall in it, of the frames imaging it, are mask pixels: undoes the tracking noise's dilation; sequences only, grid origin 0)", ValueType::choice, -inf, inf, {"majority", "union"}},
                 [] (const CommandLine &args, O &o) {
                   std::string v;
                   args.get ("-occupancy", v);
                   if (!v.empty ())
                     o.occupancy = occupancyRuleFromString (v);
                 });
    return t;
  }();
  return t;
}
const OptionTable<IsoSurfaceOptions> &
isoTable (bool with_level)
{
  using O = IsoSurfaceOptions;
  static const auto make = [] (bool level) {
    const std::string prefix = level ? "" : "iso: ";
    OptionTable<O> t;
    t.number ("-hole_radius", &O::hole_radius, prefix + "morphological closing radius, voxels (0 = off)", 0, 50, "")
        .number ("-sigma", &O::sigma, prefix + "Gaussian smoothing, voxels (0 = off)", 0, 50, "");
    if (level)
      t.number ("-iso", &O::iso_level, "iso-level on the smoothed occupancy (0..1)", 0, 1, "");
    return t;
  };
  static const OptionTable<O> alone = make (true), beside = make (false);
  return with_level ? alone : beside;
}
} // namespace

std::vector<OptionDoc>
isoSurfaceOptionDocs (bool with_level)
{
  return isoTable (with_level).docs (IsoSurfaceOptions ());
}

IsoSurfaceOptions
parseIsoSurfaceOptions (const CommandLine &args, bool with_level, IsoSurfaceOptions o)
{
  isoTable (with_level).parse (args, o);
  try
  {
    o.validate ();
  }
  catch (const std::invalid_argument &e)
  {
    throw ToolError (e.what ());
  }
  return o;
}

std::vector<OptionDoc>
maskSequenceOptionDocs ()
{
  return maskTable ().docs (MaskSequenceOptions ());
}

std::vector<OptionDoc>
freehandOptionDocs ()
{
  auto docs = maskSequenceOptionDocs ();
  for (auto &d : voxelTable ().docs (VoxelisationOptions ()))
    docs.push_back (std::move (d));
  docs.push_back ({"-save_cloud", true, "", "write the voxelised cloud (.pcd)"});
  docs.push_back ({"-save_volume", true, "", "write the occupancy volume (.vti or .mha)"});
  return docs;
}

MaskSequenceOptions
parseMaskSequenceOptions (const CommandLine &args)
{
  MaskSequenceOptions o;
  maskTable ().parse (args, o);
  try
  {
    o.validate ();
  }
  catch (const std::invalid_argument &e)
  {
    throw ToolError (std::string ("option -") + e.what ());
  }
  return o;
}

VoxelisationOptions
parseVoxelisationOptions (const CommandLine &args)
{
  VoxelisationOptions o;
  voxelTable ().parse (args, o);
  // Given with the vote (the default for sequences, decided once the input is known), these are an error there.
  for (const char *union_only : {"-min_count", "-grid_origin"})
    if (args.has (union_only) && o.occupancy == OccupancyRule::majority)
      throw ToolError (std::string ("option ") + union_only +
                       " applies to -occupancy union only (the majority vote counts pixels, on a grid anchored at 0)");
  return o;
}

FreehandSideOutputs
parseFreehandSideOutputs (const CommandLine &args)
{
  FreehandSideOutputs o;
  args.get ("-save_cloud", o.save_cloud);
  args.get ("-save_volume", o.save_volume);
  if (!o.save_cloud.empty ())
    checkWritable (o.save_cloud, {".pcd"});
  if (!o.save_volume.empty ())
    checkWritable (o.save_volume, {".vti", ".mha"});
  return o;
}

void
saveFreehandOutputs (const FreehandReconstruction &r, const FreehandSideOutputs &out)
{
  if (!out.save_cloud.empty ())
  {
    savePointCloud (out.save_cloud, *r.getVoxelCloud ());
    std::fprintf (stderr, "Wrote %s\n", out.save_cloud.c_str ());
  }
  if (!out.save_volume.empty ())
  {
    r.getOccupancy ().write (out.save_volume);
    std::fprintf (stderr, "Wrote %s\n", out.save_volume.c_str ());
  }
}

FreehandReconstruction::PhaseEvents
phasePrinter (PhaseTimer &timer)
{
  FreehandReconstruction::PhaseEvents e;
  e.started = [&timer] (const std::string &key, const std::string &what) { timer.start (key, what); };
  e.finished = [&timer] (const std::string &, double, const std::string &detail) { timer.stop (detail); };
  return e;
}

void
printWarnings (const std::vector<std::string> &warnings)
{
  for (const auto &w : warnings)
    std::fprintf (stderr, "warning: %s\n", w.c_str ());
}

MaskSequence
loadMaskSequence (const CommandLine &args, const std::string &input, PhaseTimer &timer)
{
  const MaskSequenceOptions options = parseMaskSequenceOptions (args);
  timer.start ("loading", "Loading " + input);
  MaskSequence ms = pcl_neural_sdf::loadMaskSequence (input, options);
  timer.stop (describeMaskSequence (ms));
  printWarnings (ms.warnings);
  return ms;
}

void
addFreehandJson (Json &j, const FreehandReconstruction &r)
{
  const FreehandReport &rep = r.getReport ();
  Json f;
  f.set ("from_sequence", rep.from_sequence)
      .set ("frames_total", rep.mask_stats.frames_total)
      .set ("frames_used", rep.mask_stats.frames_used)
      .set ("frames_invalid", rep.mask_stats.frames_invalid)
      .set ("frames_empty", rep.mask_stats.frames_empty)
      .set ("mask_points", rep.mask_points)
      .set ("voxels", rep.voxels)
      .set ("grid_mm", r.getOccupancy ().spacing)
      .set ("occupancy", toString (rep.occupancy));  // the rule used (the option may say "automatic")
  voxelTable ().addJson (f, r.getOptions ().voxels);
  if (rep.from_sequence)
  {
    Json d;  // the frames' common normal (zero: not parallel enough to be one sweep)
    d.set ("x", rep.sweep.direction.x ()).set ("y", rep.sweep.direction.y ()).set ("z", rep.sweep.direction.z ());
    f.set ("sweep_direction", d).set ("sweep_coherence", rep.sweep.coherence);
  }
  if (!rep.pose_smoothing.empty ())
  {
    Json ps;
    for (const auto &[pose, st] : rep.pose_smoothing)
    {
      Json one;
      one.set ("half_window", st.half_window)
          .set ("rotation_half_window", st.rotation_half_window)
          .set ("frames", st.frames)
          .set ("rms_translation_mm", st.rms_translation_mm)
          .set ("max_translation_mm", st.max_translation_mm)
          .set ("rms_rotation_deg", st.rms_rotation_deg);
      ps.set (pose, one);
    }
    f.set ("pose_smoothing", ps);
  }
  j.set ("input_cloud", f);
}
} // namespace cli
} // namespace pcl_neural_sdf
