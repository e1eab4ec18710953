#include <pcl_neural_sdf/reconstruction/freehand_reconstruction.h>

#include <pcl_neural_sdf/freehand/majority_occupancy.h>
#include <pcl_neural_sdf/io/atomic_file.h>
#include "io/printable.h"
#include "mesh/large_buffer.h"

#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <pcl_neural_sdf/mesh/point_spread.h>
#include <pcl_neural_sdf/io/cloud_io.h>
#include <pcl_neural_sdf/meshing/iso_surface.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
/** Mask points further apart than this (any axis) are an error for a sequence (not for a cloud). */
constexpr float kMaxSweepSpanMm = 2000.f;

double
now ()
{
  return std::chrono::duration<double> (std::chrono::steady_clock::now ().time_since_epoch ()).count ();
}

bool
isSequencePath (const std::string &path)
{
  const std::string e = lowerExtension (path);
  return e == ".mha" || e == ".nrrd";
}

/** Runs `fn`; an error is rethrown as the same kind with `prefix` (the input's name) in front. */
template <typename Fn>
void
naming (const std::string &prefix, Fn &&fn)
{
  try
  {
    fn ();
  }
  catch (const ReconstructionError &e)
  {
    throw ReconstructionError (prefix + ": " + e.what ());
  }
  catch (const std::invalid_argument &e)
  {
    throw std::invalid_argument (prefix + ": " + e.what ());
  }
  catch (const std::exception &e)
  {
    throw std::runtime_error (prefix + ": " + e.what ());
  }
}
/** Voxel centres as a cloud (floats, in their order). */
pcl::PointCloud<pcl::PointXYZ>::Ptr
cloudOf (const std::vector<Eigen::Vector3d> &centres)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve (centres.size ());
  detail::adviseHugePages (cloud->points.data (), centres.size () * sizeof (pcl::PointXYZ));
  for (const auto &c : centres)
    cloud->push_back (pcl::PointXYZ (float (c.x ()), float (c.y ()), float (c.z ())));
  return cloud;
}
} // namespace

std::string
toString (OccupancyRule rule)
{
  switch (rule)
  {
  case OccupancyRule::majority: return "majority";
  case OccupancyRule::union_: return "union";
  default: return "automatic";
  }
}

OccupancyRule
occupancyRuleFromString (const std::string &word)
{
  if (word == "majority")
    return OccupancyRule::majority;
  if (word == "union")
    return OccupancyRule::union_;
  if (word == "automatic")
    return OccupancyRule::automatic;
  throw std::invalid_argument ("occupancy: use majority or union, not '" + word + "'");
}

void
VoxelisationOptions::validate () const
{
  if (!(voxel_size > 0) || !std::isfinite (voxel_size))
    throw std::invalid_argument ("voxel size must be a positive number of mm, not " + std::to_string (voxel_size));
  if (!grid_origin.allFinite ())
    throw std::invalid_argument ("grid origin must be finite");
  if (min_count < 1)
    throw std::invalid_argument ("min_count must be >= 1");
  if (occupancy == OccupancyRule::majority && (min_count != 1 || !grid_origin.isZero ()))
    throw std::invalid_argument ("min_count and grid_origin apply to -occupancy union only (the majority vote counts "
                                 "pixels, on a grid anchored at 0)");
}

void
IsoSurfaceOptions::validate () const
{
  if (hole_radius < 0)
    throw std::invalid_argument ("ISO-surface hole radius must be >= 0 voxels");
  if (!(sigma >= 0) || !std::isfinite (sigma))
    throw std::invalid_argument ("ISO-surface sigma must be >= 0 voxels");
  if (!(iso_level > 0 && iso_level < 1))
    throw std::invalid_argument ("ISO-surface iso-level must be in (0, 1)");
}

FreehandReconstructionOptions
FreehandReconstructionOptions::preset (const std::string &name)
{
  FreehandReconstructionOptions o;
  if (name == "iso")
    o.method = SurfaceMethod::iso;
  else
  {
    o.learner = SdfPresets::get (name);
    o.learner_fallback = SdfPresets::fallbackOptions (name);
  }
  return o;
}

void
FreehandReconstructionOptions::validate () const
{
  input.validate ();
  voxels.validate ();
  if (method == SurfaceMethod::neural)
    learner.validate ();
  else
    iso.validate ();
}

double
FreehandReport::seconds (const std::string &phase) const
{
  double s = 0;
  for (const auto &p : phases)
    if (p.first == phase)
      s += p.second;
  return s;
}

FreehandReconstruction::FreehandReconstruction () : neural_ (std::make_shared<pcl::NeuralImplicitSurface<pcl::PointXYZ>> ())
{
}

void
FreehandReconstruction::setProgressCallback (ProgressCallback cb, int interval)
{
  progress_ = std::move (cb);
  progress_interval_ = interval < 1 ? 1 : interval;
}

void
FreehandReconstruction::started (const std::string &key, const std::string &what)
{
  phase_ = key;
  phase_start_ = now ();
  if (events_.started)
    events_.started (key, what);
}

void
FreehandReconstruction::finished (const std::string &detail)
{
  const double s = now () - phase_start_;
  report_.phases.emplace_back (phase_, s);
  if (events_.finished)
    events_.finished (phase_, s, detail);
}

void
FreehandReconstruction::loadInput (const std::string &path)
{
  report_ = FreehandReport ();
  const bool sequence = isSequencePath (path);
  if (sequence)
    options_.input.validate ();
  started ("loading", "Loading " + path);
  // The setters start a fresh report; the loading phase just timed is carried over into it.
  if (sequence)
  {
    MaskSequence ms = loadMaskSequence (path, options_.input);
    finished (describeMaskSequence (ms));
    const auto phases = report_.phases;
    setInputSequence (std::move (ms));
    report_.phases = phases;
    return;
  }
  const auto cloud = loadPointCloud (path);
  finished (std::to_string (cloud->size ()) + " points");
  const auto phases = report_.phases;
  setInputCloud (cloud);
  report_.phases = phases;
  input_name_ = path;
}

void
FreehandReconstruction::setInputSequence (MaskSequence sequence)
{
  report_ = FreehandReport ();
  input_name_ = sequence.source.empty () ? "sequence" : sequence.source;
  sequence_ = std::make_shared<MaskSequence> (std::move (sequence));
  report_.from_sequence = true;
  report_.warnings = sequence_->warnings;
  report_.pose_smoothing = sequence_->pose_smoothing;
  mask_points_.reset ();
  runs_.reset ();
  voxel_cloud_.reset ();
}

void
FreehandReconstruction::setInputCloud (const pcl::PointCloud<pcl::PointXYZ>::ConstPtr &cloud)
{
  if (!cloud)
    throw std::invalid_argument ("FreehandReconstruction: no input cloud");
  report_ = FreehandReport ();
  input_name_ = "input cloud";
  sequence_.reset ();
  runs_.reset ();
  mask_points_ = cloud;
  voxel_cloud_.reset ();
}

pcl::PointCloud<pcl::PointXYZ>::ConstPtr
FreehandReconstruction::getMaskPoints () const
{
  if (!mask_points_ && runs_)
    mask_points_ = MaskToPointCloud::toCloud (*runs_);
  return mask_points_;
}

void
FreehandReconstruction::voxeliseByMajority ()
{
  const VoxelisationOptions &v = options_.voxels;
  started ("voxelising", "Majority-vote voxel grid " + std::to_string (v.voxel_size) + " mm" + (v.boundary_only ? " (boundary voxels)" : ""));
  naming (input_name_, [&] {
    volume_ = majorityVoteOccupancy (*runs_, sequence_->sequence.width, sequence_->sequence.height,
                                     sequence_->mapper.getImageToProbe (), v.voxel_size);
  });
  if (v.min_component > 1)
    volume_.removeSmallComponents (1, v.min_component);
  voxel_cloud_ = cloudOf (volume_.occupiedCentres (1, v.boundary_only));
  finished (std::to_string (voxel_cloud_->size ()) + " voxels");
}

void
FreehandReconstruction::voxeliseByUnion ()
{
  const VoxelisationOptions &v = options_.voxels;
  started ("voxelising", "Voxel grid " + std::to_string (v.voxel_size) + " mm" + (v.boundary_only ? " (boundary voxels)" : ""));
  pcl::VoxelGridOccupancy<pcl::PointXYZ> vg;
  vg.setInputCloud (mask_points_);
  vg.setLeafSize (v.voxel_size);
  vg.setGridOrigin (v.grid_origin);
  vg.setMinimumCount (v.min_count);
  vg.setMinimumComponentSize (v.min_component);
  vg.setBoundaryOnly (v.boundary_only);
  voxel_cloud_.reset (new pcl::PointCloud<pcl::PointXYZ>);
  naming (input_name_, [&] { vg.filter (*voxel_cloud_); });
  volume_ = vg.getOccupancy ();
  finished (std::to_string (voxel_cloud_->size ()) + " voxels");
}

void
FreehandReconstruction::computeVoxelCloud ()
{
  if (!sequence_ && !mask_points_)
    throw std::invalid_argument ("FreehandReconstruction: no input (loadInput, setInputSequence or setInputCloud)");
  OccupancyRule rule = options_.voxels.occupancy;
  if (rule == OccupancyRule::automatic)
    rule = sequence_ ? OccupancyRule::majority : OccupancyRule::union_;
  {
    VoxelisationOptions v = options_.voxels;
    v.occupancy = rule;
    v.validate ();
  }
  if (rule == OccupancyRule::majority && !sequence_)
    throw std::invalid_argument ("-occupancy majority needs a tracked sequence (the frames vote), not the point cloud " +
                                 input_name_);
  report_.occupancy = rule;
  if (sequence_)
  {
    // The selected pixels as runs along the rows; the points themselves only where the rule counts points (union).
    started ("eq1", "Mapping mask pixels to 3D (Eq. 1)");
    mask_points_.reset ();
    if (!runs_ || options_.keep_images)  // runs of frames whose pixels are gone are kept, not recomputed
      naming (input_name_, [&] { runs_ = std::make_shared<const MaskToPointCloud::SequenceRuns> (sequence_->mapper.runs (sequence_->sequence)); });
    if (!options_.keep_images)
    {
      for (TrackedFrame &f : sequence_->sequence.frames)
        std::vector<std::uint8_t> ().swap (f.pixels);
#ifdef __GLIBC__
      malloc_trim (0);  // frames of half a megabyte each lie in the heap, whose free middle stays mapped until trimmed
#endif
    }
    const MaskToPointCloud::Stats &st = report_.mask_stats = runs_->stats;
    if (rule == OccupancyRule::union_)
      mask_points_ = MaskToPointCloud::toCloud (*runs_);
    finished (std::to_string (st.points) + " points from " + std::to_string (st.frames_used) + " frames, " +
              std::to_string (st.frames_invalid) + " skipped (INVALID transform or image)");
    if (st.points == 0)
      throw std::runtime_error (input_name_ + ": the masks select no pixel (empty masks, or -labels/-clip exclude everything)");
  }
  static_assert (sizeof (pcl::PointXYZ) == 4 * sizeof (float), "x y z and a pad");
  const PointSpread spread =
      mask_points_ ? measurePointSpread (reinterpret_cast<const float *> (mask_points_->points.data ()), mask_points_->size (), 4)
                   : runs_->spread ();
  if (sequence_)
  {
    // No ultrasound sweep spans metres: frames that do are tracking glitches or wrong units, and a grid over them is
    // minutes of work on empty space for a mesh that cannot be right (odd frames moved 10 m: 70+ s before).
    const Eigen::Vector3d span = spread.box_max - spread.box_min;
    if (span.maxCoeff () > kMaxSweepSpanMm)
    {
      char buf[200];  // as doubles: an int cast of a span of 1e12 mm printed -2147483648
      std::snprintf (buf, sizeof buf, "%.0f x %.0f x %.0f mm, more than any ultrasound sweep (%.0f mm)", span.x (),
                     span.y (), span.z (), kMaxSweepSpanMm);
      throw std::runtime_error (input_name_ + ": the masks' points span " + buf +
                                ": tracking jumps (see the warning) or a wrong unit in the poses");
    }
  }
  checkSpansAVolume (spread);
  report_.mask_points = spread.points;
  if (rule == OccupancyRule::majority)
    voxeliseByMajority ();
  else
    voxeliseByUnion ();
  report_.voxels = voxel_cloud_->size ();
  if (voxel_cloud_->empty ())
  {
    const VoxelisationOptions &v = options_.voxels;
    throw std::runtime_error (input_name_ + ": no voxel reaches -min_count " + std::to_string (v.min_count) +
                              (v.min_component > 1 ? " in a piece of -min_component " + std::to_string (v.min_component) + " voxels" : "") +
                              " (the points span " + printableNumber (spread.principal_extent[0]) + " mm, the voxels are " +
                              printableNumber (v.voxel_size) + " mm)");
  }
}

pcl::PointCloud<pcl::PointXYZ>::ConstPtr
FreehandReconstruction::learnerCloud (const SdfOptions &learner) const
{
  // The grid learner reads a sweep's solid by its outside (a flood fill from the box) and pulls towards the voxels
  // within target_band cells of its start's surface next to an empty node (within 1.7 cells): the voxels deeper than
  // twice that band from every empty voxel change neither (the mesh is the same, bit for bit), and a large bone's
  // interior is most of its voxels (16 of 17 million at 240 mm).
  if (!sequence_ || report_.occupancy != OccupancyRule::majority || options_.voxels.boundary_only ||
      learner.field != FieldType::Grid || learner.grid.cloud_kind != CloudKind::Volumetric)
    return voxel_cloud_;
  const int depth = int (std::ceil ((2 * learner.grid.target_band + 4) * std::max (1.0, learner.grid.cell)));
  // The voxel cloud of a majority vote without boundary_only is every occupied voxel's centre in the volume's order
  // (voxeliseByMajority): the shell's points are those flagged.
  const std::vector<unsigned char> in = volume_.occupiedShellMask (1, depth);
  std::size_t kept = 0;
  for (const unsigned char flag : in)
    kept += flag;
  // Where the shell is nearly every voxel (a thin bone) the voxel cloud itself: the deeper voxels change nothing, and
  // a copy of 9 in 10 voxels would be held beside it (124 MB for a 240 mm bone, 0.4 GB three times larger).
  if (10 * kept >= 9 * voxel_cloud_->size ())
    return voxel_cloud_;
  pcl::PointCloud<pcl::PointXYZ>::Ptr shell (new pcl::PointCloud<pcl::PointXYZ>);
  shell->reserve (kept);
  detail::adviseHugePages (shell->points.data (), kept * sizeof (pcl::PointXYZ));
  std::size_t point = 0;
  for (std::size_t v = 0; v < in.size (); ++v)
    if (volume_.counts[v] >= 1)
    {
      if (in[v])
        shell->push_back ((*voxel_cloud_)[point]);
      ++point;
    }
  return shell;
}

void
FreehandReconstruction::checkSpansAVolume (const PointSpread &spread) const
{
  try
  {
    checkPointsSpanAVolume (spread);
  }
  catch (const std::invalid_argument &e)
  {
    std::string why;
    if (sequence_)  // the frames' planes coincide: the probe did not move (or one frame); smoothing leaves rounding
    {
      std::vector<const Eigen::Matrix4d *> poses;
      for (const TrackedFrame &f : sequence_->sequence.frames)
        if (const Eigen::Matrix4d *m = f.validTransform ("ProbeToTracker"))
          if (std::none_of (poses.begin (), poses.end (), [&] (const Eigen::Matrix4d *q) { return q->isApprox (*m, 1e-9); }))
            poses.push_back (m);
      why = " (the sequence has " + std::to_string (poses.size ()) + " distinct probe pose" +
            (poses.size () == 1 ? "" : "s") + ": a sweep must move the probe across the object)";
    }
    throw std::runtime_error (input_name_ + ": " + e.what () + why);
  }
}

void
FreehandReconstruction::reconstruct (pcl::PolygonMesh &mesh)
{
  options_.validate ();
  if (!voxel_cloud_)
    computeVoxelCloud ();
  if (options_.method == SurfaceMethod::iso)
  {
    const IsoSurfaceOptions &o = options_.iso;
    OccupancyIsoSurface iso;
    iso.setHoleFillingRadius (o.hole_radius);
    iso.setGaussianSigma (o.sigma);
    iso.setIsoLevel (o.iso_level);
    started ("meshing", "ISO-surface (closing " + std::to_string (o.hole_radius) + ", sigma " + std::to_string (o.sigma) + ")");
    naming (input_name_, [&] { iso.reconstruct (volume_, mesh); });
    finished ();
    if (mesh.polygons.empty ())  // the input's problem, not the output file's
      throw ReconstructionError (input_name_ + ": the ISO-surface is empty: no voxel stays above the iso-level " +
                                 printableNumber (o.iso_level) + " after the closing and the blur (" +
                                 std::to_string (report_.voxels) + " occupied voxels)");
    return;
  }
  SdfOptions learner = options_.learner;
  if (sequence_ && learner.grid.cloud_kind == CloudKind::Automatic)
    learner.grid.cloud_kind = CloudKind::Volumetric;  // a sweep's voxels fill the object: no question to ask the data
  if (sequence_ && learner.meshing.trim == TrimMode::Automatic)
    learner.meshing.trim = TrimMode::Off;  // nor whether it is an open scan: the object is closed
  if (sequence_)
  {
    report_.sweep = sweepDirection (sequence_->sequence, sequence_->mapper);
    if (learner.grid.sweep_direction == std::array<double, 3>{{0, 0, 0}})
      for (int a = 0; a < 3; ++a)
        learner.grid.sweep_direction[a] = report_.sweep.direction[a];
  }
  neural_ = std::make_shared<pcl::NeuralImplicitSurface<pcl::PointXYZ>> ();
  neural_->setOptions (learner);
  if (options_.learner_fallback)  // used only where the grid finds no enclosed volume
    neural_->setFallbackOptions (*options_.learner_fallback);
  if (progress_)
    neural_->setProgressCallback (progress_, progress_interval_);
  neural_->setInputCloud (learnerCloud (learner));
  std::string along;
  if (learner.field == FieldType::Grid && learner.grid.sweep_blur > 1)
  {
    const Eigen::Vector3d d (learner.grid.sweep_direction[0], learner.grid.sweep_direction[1], learner.grid.sweep_direction[2]);
    std::ostringstream m;
    m << std::fixed << std::setprecision (2);
    if (d.norm () > 0)
      m << "; warm start blurred " << learner.grid.sweep_blur << "x along the sweep (" << d.x () << ", " << d.y () << ", "
        << d.z () << ")";
    else if (sequence_)
      m << "; no sweep direction (the frames' normals' coherence " << report_.sweep.coherence << " < 0.90): the blur the same in all";
    else
      m << "; a point cloud has no sweep direction: the blur the same in all";
    along = m.str ();
  }
  started ("reconstruction", "Reconstructing (sampling, training, meshing" + along + ")\n");
  naming (input_name_, [&] { neural_->reconstruct (mesh); });
  finished ();
}
} // namespace pcl_neural_sdf
