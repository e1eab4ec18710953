#pragma once

#include <pcl_neural_sdf/mesh/point_spread.h>
#include <pcl_neural_sdf/filters/voxel_occupancy.h>
#include <pcl_neural_sdf/freehand/mask_sequence.h>
#include <pcl_neural_sdf/freehand/sweep_direction.h>
#include <pcl_neural_sdf/sdf/sdf_options.h>
#include <pcl_neural_sdf/sdf/sdf_presets.h>
#include <pcl_neural_sdf/surface/neural_implicit_surface.h>

#include <pcl/PolygonMesh.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace pcl_neural_sdf
{
/** Which voxels of the grid are the object. */
enum class OccupancyRule
{
  automatic,  ///< majority for a tracked sequence, union for a point cloud (it has no frames to vote)
  majority,   ///< more than half of the pixels that fall in a voxel, of the frames imaging it, are mask pixels
  union_      ///< a voxel holding min_count mask points (the envelope of the frames: grows by the tracking noise)
};

/** Eq. 1 points → the voxel grid → the cloud the surface is learned from (volumetric, or its boundary). */
struct VoxelisationOptions
{
  double voxel_size = 0.5;  ///< mm (paper Table V: 0.5 EM tracker, 0.1 optical, 0.2 carotid)
  OccupancyRule occupancy = OccupancyRule::automatic;
  Eigen::Vector3d grid_origin = Eigen::Vector3d::Zero ();  ///< union only (the majority vote's grid is anchored at 0)
  std::uint32_t min_count = 1;     ///< union only: voxels with fewer points are dropped
  /** Occupied 26-connected pieces of fewer voxels are dropped (speckle blobs; 0 = keep all). The simulator's speckle
    * (blobs in one frame) is a few voxels; larger thresholds measured the same (docs/method.md). */
  std::size_t min_component = 20;
  bool boundary_only = false;  ///< keep the boundary voxels only (a surface point cloud, the paper's "SPC")

  /** Throws std::invalid_argument naming the setting. */
  void validate () const;
};

/** How the surface is made from the voxels. */
enum class SurfaceMethod
{
  neural,  ///< the learned signed distance (NeuralImplicitSurface with `neural`: the method, or a baseline preset)
  iso      ///< ISO-surface of the occupancy: closing, Gaussian smoothing, marching cubes (OccupancyIsoSurface)
};

struct IsoSurfaceOptions
{
  int hole_radius = 1;     ///< morphological closing radius, voxels (0 = off)
  double sigma = 1.0;      ///< Gaussian smoothing, voxels (0 = off)
  double iso_level = 0.5;  ///< on the smoothed occupancy, in (0, 1)
  void validate () const;
};

/** Every setting of the freehand path, with the defaults the tools show. */
struct FreehandReconstructionOptions
{
  MaskSequenceOptions input;  ///< sequences only
  VoxelisationOptions voxels;
  SurfaceMethod method = SurfaceMethod::neural;
  SdfOptions learner = SdfPresets::get ("auto");  ///< the learned field's settings (method neural)
  /** The learner used instead of `learner` where its grid field finds no enclosed volume (a -spc shell with holes):
    * SdfPresets::fallback (small_network for auto on a CPU; none, an error, for every other preset). */
  std::optional<SdfOptions> learner_fallback = SdfPresets::fallbackOptions ("auto");
  IsoSurfaceOptions iso;
  /** A sequence's frames keep their pixels after Eq. 1. With false they are freed once Eq. 1 has the masks' runs (the
    * vote and every later step read those): a 240 mm bone's 505 frames of 1240 × 391 pixels are 245 MB, the same
    * bone at ×1.5 its 823 MB. getSequence () then holds the poses and no pixels, and computeVoxelCloud () again
    * reuses the runs. */
  bool keep_images = true;

  /** "iso" (the ISO-surface), or a learner preset of SdfPresets (auto, grid, small_network, funsr, paper,
    * neural_pull, scc_only, adl_only) with the neural method and that preset's fallback; the other settings keep
    * their defaults. Throws std::invalid_argument on an unknown name. */
  static FreehandReconstructionOptions preset (const std::string &name);

  /** Every part's validate (), and the rules between them. Throws std::invalid_argument naming the setting. */
  void validate () const;
};

/** What a run did: per-phase seconds (in order), the input's counts, warnings. */
struct FreehandReport
{
  std::vector<std::pair<std::string, double>> phases;  ///< "loading", "eq1", "voxelising", "reconstruction" | "meshing"
  bool from_sequence = false;
  OccupancyRule occupancy = OccupancyRule::automatic;  ///< the rule used (never automatic once voxelised)
  MaskToPointCloud::Stats mask_stats;                  ///< sequences: frames used, skipped, empty; points
  std::size_t mask_points = 0;                         ///< Eq. 1 points (or the input cloud's)
  std::size_t voxels = 0;                              ///< points of the voxelised cloud
  std::vector<std::string> warnings;                   ///< e.g. tracking jumps, with the file and frame numbers
  std::vector<std::pair<std::string, PoseSmoothingStats>> pose_smoothing;  ///< MaskSequence::pose_smoothing
  SweepDirection sweep;  ///< sequences: the frames' common normal (SdfOptions::sweep_direction, when not set)
  double seconds (const std::string &phase) const;     ///< 0 when the phase did not run
};

/** The freehand pipeline of the paper as one class: a tracked sequence of masks (+ calibration), or any point cloud
  * → Eq. 1 → voxel grid (majority vote or union, speckle filter, volumetric or boundary-only) → a mesh by the
  * learned SDF (any preset: the method, Neural-Pull, each constraint alone) or the ISO-surface baseline. The mesh is
  * in the sequence's tracker (or reference) frame, in mm; in the cloud's own frame and units for a cloud.
  *
  *   auto options = pcl_neural_sdf::FreehandReconstructionOptions::preset ("small_network");
  *   options.input.config_file = "config.xml";  // Image→Probe (else the sequence's ImageToProbe field)
  *   pcl_neural_sdf::FreehandReconstruction r;
  *   r.setOptions (options);                     // before the input: the sequence's mapper is made from them
  *   r.loadInput ("sweep.igs.mha");
  *   pcl::PolygonMesh mesh;
  *   r.reconstruct (mesh);
  *
  * What pcl_us_reconstruct and pcl_iso_surface run. Errors throw (std::runtime_error, std::invalid_argument,
  * ReconstructionError) with a one-line message naming the file or setting. */
class FreehandReconstruction
{
public:
  /** A phase begins (`what` is a human-readable line) or ends (`detail`: counts, `seconds`). */
  struct PhaseEvents
  {
    std::function<void (const std::string &key, const std::string &what)> started;
    std::function<void (const std::string &key, double seconds, const std::string &detail)> finished;
  };

  FreehandReconstruction ();
  std::string getClassName () const { return "FreehandReconstruction"; }

  /** Set them before the input (loadInput reads the calibration they name); the voxel cloud is recomputed. */
  void setOptions (const FreehandReconstructionOptions &o)
  {
    options_ = o;
    voxel_cloud_.reset ();
  }
  const FreehandReconstructionOptions &getOptions () const { return options_; }

  /** Training progress every `interval` iterations (neural method); returning false stops training, the current
    * field is still meshed. */
  void setProgressCallback (ProgressCallback cb, int interval = 100);
  void setPhaseEvents (PhaseEvents events) { events_ = std::move (events); }

  /** A tracked sequence (.mha, .nrrd; with options.input's calibration) or a point cloud (.pcd, .ply, .xyz), by its
    * extension. Throws std::runtime_error naming the file. */
  void loadInput (const std::string &path);
  /** A sequence already read (or simulated), with its mapper (see makeMaskSequence). */
  void setInputSequence (MaskSequence sequence);
  void setInputCloud (const pcl::PointCloud<pcl::PointXYZ>::ConstPtr &cloud);

  /** Eq. 1 and the voxel grid, per the options; reconstruct () calls it when it has not run. Throws
    * std::runtime_error naming the input where its points span no volume (one frame, a probe that did not move, a
    * flat or linear cloud) or a few lie far from the rest (checkPointsSpanAVolume), before any grid is built. */
  void computeVoxelCloud ();
  /** Voxelises if needed, then meshes by the chosen method. The mesh is welded and closed where the method closes it. */
  void reconstruct (pcl::PolygonMesh &mesh);

  /** The Eq. 1 points (or the input cloud), the voxelised cloud and its occupancy volume. A sequence's majority vote
    * never holds its Eq. 1 points (it counts its pixels from their runs along the rows): they are mapped on the first
    * call here. */
  pcl::PointCloud<pcl::PointXYZ>::ConstPtr getMaskPoints () const;
  pcl::PointCloud<pcl::PointXYZ>::ConstPtr getVoxelCloud () const { return voxel_cloud_; }
  const OccupancyVolume &getOccupancy () const { return volume_; }
  /** The input sequence (its frames without pixels once Eq. 1 ran with keep_images false). */
  const MaskSequence *getSequence () const { return sequence_ ? sequence_.get () : nullptr; }
  /** The learner of the last neural run: its field (save, re-mesh), training and meshing reports. */
  const pcl::NeuralImplicitSurface<pcl::PointXYZ> &getNeuralSurface () const { return *neural_; }
  const FreehandReport &getReport () const { return report_; }

private:
  void checkSpansAVolume (const PointSpread &spread) const;
  /** The voxels the learner is given: a sweep's outer layers for the grid learner (occupiedShell), else all. */
  pcl::PointCloud<pcl::PointXYZ>::ConstPtr learnerCloud (const SdfOptions &learner) const;
  void started (const std::string &key, const std::string &what);
  void finished (const std::string &detail = "");
  void voxeliseByMajority ();
  void voxeliseByUnion ();

  FreehandReconstructionOptions options_;
  PhaseEvents events_;
  ProgressCallback progress_;
  int progress_interval_ = 100;
  std::string input_name_ = "input";
  std::shared_ptr<MaskSequence> sequence_;
  mutable pcl::PointCloud<pcl::PointXYZ>::ConstPtr mask_points_;
  std::shared_ptr<const MaskToPointCloud::SequenceRuns> runs_;  ///< a sequence's selected pixels, once computeVoxelCloud ran
  pcl::PointCloud<pcl::PointXYZ>::Ptr voxel_cloud_;
  OccupancyVolume volume_;
  std::shared_ptr<pcl::NeuralImplicitSurface<pcl::PointXYZ>> neural_;
  FreehandReport report_;
  std::string phase_;
  double phase_start_ = 0;
};

/** "automatic", "majority", "union"; and back (throws std::invalid_argument on another word). */
std::string toString (OccupancyRule rule);
OccupancyRule occupancyRuleFromString (const std::string &word);
} // namespace pcl_neural_sdf
