#include "freehand_input.h"

#include <pcl/io/pcd_io.h>

#include <cstdio>

namespace pcl_neural_sdf
{
namespace tools
{
namespace
{
/** Speckle blobs (the simulator's: 0.6 mm, in one frame) are a few voxels at 0.5 mm; 20 and 50 measured the same
  * (docs/method.md). */
constexpr int kDefaultMinComponent = 20;
} // namespace

std::vector<OptionDoc>
maskSequenceOptionDocs ()
{
  return {
      {"-config", true, "", "PLUS device-set config holding <Transform From=\"Image\" To=\"Probe\">"},
      choiceOption ("-frame", "tracker", "tracker | reference: the frame of the output (Eq. 1)", {"tracker", "reference"}),
      integerOption ("-skip", 1, "use every N-th frame", 1, 1e6),
      {"-clip", true, "", "x0,y0,w,h: only pixels in this rectangle"},
      {"-fan", true, "", "ax,ay,rmin,rmax,amin,amax: convex-probe fan (apex and radii in pixels, angles in degrees from +y)"},
      {"-labels", true, "", "comma-separated mask values that are the object (default: any non-zero)"},
  };
}

std::vector<OptionDoc>
freehandOptionDocs ()
{
  auto d = maskSequenceOptionDocs ();
  d.insert (d.end (), {
      numberOption ("-grid", 0.5, "voxel size in mm (paper Table V: 0.5 EM tracker, 0.1 optical, 0.2 carotid)", 0.01, 100),
      {"-grid_origin", true, "0,0,0", "fixed origin of the voxel grid, mm (-occupancy union only)", ValueType::text,
       -std::numeric_limits<double>::infinity (), std::numeric_limits<double>::infinity (), {}, true},
      integerOption ("-min_count", 1, "voxels with fewer points are dropped (speckle; -occupancy union only)", 1, 1e9, true),
      integerOption ("-min_component", kDefaultMinComponent, "occupied 26-connected pieces of fewer voxels are dropped (speckle blobs; 0 = keep all)", 0, 1e9),
      {"-spc", false, "off", "keep boundary voxels only (surface point cloud) instead of all (volumetric)"},
      {"-occupancy", true, "majority (sequences), union (clouds)", "union (a voxel is occupied when -min_count mask points fall in it) | majority (when more than half of the pixels that fall in it, of the frames imaging it, are mask pixels: undoes the tracking noise's dilation; sequences only, grid origin 0)", ValueType::choice, -std::numeric_limits<double>::infinity (), std::numeric_limits<double>::infinity (), {"majority", "union"}},
      {"-save_cloud", true, "", "write the voxelised cloud (.pcd)"},
      {"-save_volume", true, "", "write the occupancy volume (.vti or .mha)"},
  });
  return d;
}

namespace
{
bool
isSequence (const std::string &path)
{
  const std::string e = lowerExtension (path);
  return e == ".mha" || e == ".nrrd";
}
} // namespace

MaskSequence
loadMaskSequence (int argc, char **argv, const std::string &input, PhaseTimer &timer)
{
  std::string config, frame = "tracker", clip, fan, labels;
  int skip = 1;
  parseValue (argc, argv, "-config", config);
  parseValue (argc, argv, "-frame", frame);
  parseValue (argc, argv, "-skip", skip);
  parseValue (argc, argv, "-clip", clip);
  parseValue (argc, argv, "-fan", fan);
  parseValue (argc, argv, "-labels", labels);
  if (frame != "tracker" && frame != "reference")
    throw ToolError ("option -frame: use tracker or reference, not '" + frame + "'");
  if (skip < 1)
    throw ToolError ("option -skip must be >= 1");
  MaskSequence ms;
  timer.start ("loading", "Loading " + input);
  TrackedSequence &seq = ms.sequence;
  try
  {
    seq = readTrackedSequence (input);
  }
  catch (const std::exception &e)
  {
    throw ToolError (e.what ());
  }
  timer.stop (std::to_string (seq.frames.size ()) + " frames " + std::to_string (seq.width) + "x" + std::to_string (seq.height));
  // The poses Eq. 1 uses: ProbeToTracker, and ReferenceToTracker for the reference frame.
  std::vector<std::string> poses{"ProbeToTracker"};
  if (frame == "reference")
    poses.push_back ("ReferenceToTracker");
  for (const auto &pose : poses)
  {
    const std::string jumps = trackingJumps (seq, pose);
    if (!jumps.empty ())
      std::fprintf (stderr, "warning: %s: %s\n", input.c_str (), jumps.c_str ());
  }
  MaskToPointCloud &m2p = ms.mapper;
  Eigen::Matrix4d i2p;
  try
  {
    if (!config.empty ())
      i2p = readConfigTransform (config, "Image", "Probe");
    else
    {
      const Eigen::Matrix4d *t = seq.frames.empty () ? nullptr : seq.frames[0].validTransform ("ImageToProbe");
      if (!t)
        throw ToolError (input + ": no ImageToProbe in the sequence; give the calibration with -config cfg.xml");
      i2p = *t;
    }
  }
  catch (const ToolError &)
  {
    throw;
  }
  catch (const std::exception &e)
  {
    throw ToolError (e.what ());
  }
  ms.calibration_source = config.empty () ? input : config;
  if (!isRigid (i2p, true))
    throw ToolError (ms.calibration_source + ": ImageToProbe is degenerate (not rotation × pixel scales)");
  m2p.setImageToProbe (i2p);
  m2p.setCoordinateFrame (frame == "tracker" ? MaskToPointCloud::Frame::Tracker : MaskToPointCloud::Frame::Reference);
  m2p.setFrameInterval (skip);
  if (!clip.empty ())
  {
    const auto c = numberList (clip, "-clip");
    if (c.size () != 4)
      throw ToolError ("option -clip needs x0,y0,w,h");
    m2p.setClipRectangle (int (c[0]), int (c[1]), int (c[2]), int (c[3]));
  }
  if (!fan.empty ())
  {
    const auto f = numberList (fan, "-fan");
    if (f.size () != 6 || !(f[3] > f[2]) || !(f[5] > f[4]))
      throw ToolError ("option -fan needs ax,ay,rmin,rmax,amin,amax with rmax > rmin and amax > amin");
    m2p.setFanMask (f[0], f[1], f[2], f[3], f[4], f[5]);
  }
  if (!labels.empty ())
  {
    std::vector<int> l;
    for (double v : numberList (labels, "-labels"))
      l.push_back (int (v));
    m2p.setLabels (l);
  }
  return ms;
}

FreehandInput
loadFreehandInput (int argc, char **argv, const std::string &input, PhaseTimer &timer)
{
  FreehandInput in;
  std::string grid_origin = "0,0,0", save_cloud, save_volume;
  int min_count = 1, min_component = kDefaultMinComponent;
  double grid = 0.5;
  parseValue (argc, argv, "-grid", grid);
  parseValue (argc, argv, "-min_component", min_component);
  parseValue (argc, argv, "-grid_origin", grid_origin);
  parseValue (argc, argv, "-min_count", min_count);
  parseValue (argc, argv, "-save_cloud", save_cloud);
  parseValue (argc, argv, "-save_volume", save_volume);
  std::string occupancy = isSequence (input) ? "majority" : "union";  // a point cloud has no frames to vote
  parseValue (argc, argv, "-occupancy", occupancy);
  if (occupancy != "union" && occupancy != "majority")
    throw ToolError ("option -occupancy: use union or majority, not '" + occupancy + "'");
  if (!(grid > 0))
    throw ToolError ("option -grid must be > 0");
  in.occupancy = occupancy;
  if (occupancy == "majority")
    for (const char *union_only : {"-min_count", "-grid_origin"})
      if (hasSwitch (argc, argv, union_only))
        throw ToolError (std::string ("option ") + union_only +
                         " applies to -occupancy union only (the majority vote counts pixels, on a grid anchored at 0)");
  if (min_count < 1 || min_component < 0)
    throw ToolError ("option -min_count must be >= 1 and -min_component >= 0");
  const auto origin = numberList (grid_origin, "-grid_origin");
  if (origin.size () != 3)
    throw ToolError ("option -grid_origin needs 3 numbers");
  if (!save_cloud.empty ())
    checkWritable (save_cloud, {".pcd"});
  if (!save_volume.empty ())
    checkWritable (save_volume, {".vti", ".mha"});

  if (isSequence (input))
  {
    in.from_sequence = true;
    const MaskSequence ms = loadMaskSequence (argc, argv, input, timer);
    const TrackedSequence &seq = ms.sequence;
    const MaskToPointCloud &m2p = ms.mapper;
    timer.start ("eq1", "Mapping mask pixels to 3D (Eq. 1)");
    try
    {
      in.raw = m2p.compute (seq, &in.stats);
    }
    catch (const std::exception &e)
    {
      throw ToolError (input + ": " + e.what ());
    }
    timer.stop (std::to_string (in.stats.points) + " points from " + std::to_string (in.stats.frames_used) + " frames, " +
                std::to_string (in.stats.frames_invalid) + " skipped (INVALID transform or image)");
    if (in.raw->empty ())
      throw ToolError (input + ": the masks select no pixel (empty masks, or -labels/-clip exclude everything)");
    if (occupancy == "majority")
    {
      timer.start ("voxelising", "Majority-vote voxel grid " + std::to_string (grid) + " mm" +
                                     (hasSwitch (argc, argv, "-spc") ? " (boundary voxels)" : ""));
      try
      {
        in.volume = majorityVoteOccupancy (seq, m2p, grid);
      }
      catch (const std::exception &e)
      {
        throw ToolError (input + ": " + e.what ());
      }
      if (min_component > 1)
        in.volume.removeSmallComponents (1, std::size_t (min_component));
      in.min_component = std::size_t (min_component);
      in.voxels.reset (new pcl::PointCloud<pcl::PointXYZ>);
      for (const auto &c : in.volume.occupiedCentres (1, hasSwitch (argc, argv, "-spc")))
        in.voxels->push_back (pcl::PointXYZ (float (c.x ()), float (c.y ()), float (c.z ())));
      timer.stop (std::to_string (in.voxels->size ()) + " voxels");
    }
  }
  else if (occupancy == "majority")
    throw ToolError ("-occupancy majority needs a tracked sequence (the frames vote), not the point cloud " + input);
  else
  {
    timer.start ("loading", "Loading " + input);
    in.raw = loadPointCloud (input);
    timer.stop (std::to_string (in.raw->size ()) + " points");
  }

  if (occupancy == "union")
  {
    timer.start ("voxelising", "Voxel grid " + std::to_string (grid) + " mm" + (hasSwitch (argc, argv, "-spc") ? " (boundary voxels)" : ""));
    pcl::VoxelGridOccupancy<pcl::PointXYZ> vg;
    vg.setInputCloud (in.raw);
    vg.setLeafSize (grid);
    vg.setGridOrigin (Eigen::Vector3d (origin[0], origin[1], origin[2]));
    vg.setMinimumCount (static_cast<std::uint32_t> (min_count));
    vg.setMinimumComponentSize (std::size_t (min_component));
    in.min_component = std::size_t (min_component);
    vg.setBoundaryOnly (hasSwitch (argc, argv, "-spc"));
    in.voxels.reset (new pcl::PointCloud<pcl::PointXYZ>);
    try
    {
      vg.filter (*in.voxels);
    }
    catch (const std::exception &e)
    {
      throw ToolError (input + ": " + e.what ());
    }
    in.volume = vg.getOccupancy ();
    timer.stop (std::to_string (in.voxels->size ()) + " voxels");
  }
  if (in.voxels->empty ())
    throw ToolError (input + ": no voxel reaches -min_count " + std::to_string (min_count) +
                     (min_component > 1 ? " in a piece of -min_component " + std::to_string (min_component) + " voxels" : ""));
  in.save_cloud = save_cloud;
  in.save_volume = save_volume;
  return in;
}

void
saveFreehandOutputs (const FreehandInput &in)
{
  if (!in.save_cloud.empty ())
  {
    savePointCloud (in.save_cloud, *in.voxels);
    std::fprintf (stderr, "Wrote %s\n", in.save_cloud.c_str ());
  }
  if (!in.save_volume.empty ())
  {
    try
    {
      in.volume.write (in.save_volume);
    }
    catch (const std::exception &e)
    {
      throw ToolError (e.what ());
    }
    std::fprintf (stderr, "Wrote %s\n", in.save_volume.c_str ());
  }
}

void
addFreehandJson (Json &j, const FreehandInput &in, int argc, char **argv)
{
  Json f;
  f.set ("from_sequence", in.from_sequence)
      .set ("frames_total", in.stats.frames_total)
      .set ("frames_used", in.stats.frames_used)
      .set ("frames_invalid", in.stats.frames_invalid)
      .set ("frames_empty", in.stats.frames_empty)
      .set ("mask_points", in.raw ? in.raw->size () : 0)
      .set ("voxels", in.voxels ? in.voxels->size () : 0)
      .set ("grid_mm", in.volume.spacing)
      .set ("min_component_voxels", in.min_component)
      .set ("surface_point_cloud", hasSwitch (argc, argv, "-spc"))
      .set ("occupancy", in.occupancy);
  j.set ("input_cloud", f);
}
} // namespace tools
} // namespace pcl_neural_sdf
