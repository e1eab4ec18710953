#pragma once

#include <pcl_neural_sdf/meshing/mesh_projection.h>
#include <pcl_neural_sdf/meshing/mesh_trimming.h>
#include <pcl_neural_sdf/meshing/sdf_mesher.h>
#include <pcl_neural_sdf/sdf/sdf_field.h>
#include <pcl_neural_sdf/sdf/sdf_options.h>
#include <pcl_neural_sdf/sdf/sdf_presets.h>
#include <pcl_neural_sdf/sdf/sdf_trainer.h>

#include <pcl/surface/reconstruction.h>
#include <pcl/pcl_exports.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace pcl
{
/** \brief Implicit surface reconstruction of a point cloud by a learned signed distance field, after Chen et al.,
  * "Neural Implicit Surface Reconstruction for Freehand 3D Ultrasound Volumetric Point Clouds with Geometric
  * Constraints" (FUNSR): the field is fitted with the pull loss and the sign consistency constraint (SCC), then its
  * zero level set is meshed with marching cubes.
  *
  * By default (preset "auto", pcl_neural_sdf::SdfPresets) on a CPU the field is a grid of SDF values, warm-started
  * from the cloud's occupancy (or, for a cloud of surface points, from the middle of a shell around them) and trained
  * with the pull loss and SCC in seconds, with no network; where the cloud encloses no volume a small network
  * (4×128, 800 steps) learns it instead. On CUDA (setPreset ("auto") after setDevice ("cuda")) it is the paper's
  * reference: an 8×256 network with the pull loss, SCC and the on-surface adversarial constraint (OSC-ADL). OSC-ADL
  * is off on the CPU path, and with the reference's discriminator it has no gradient (docs/method.md).
  *
  * The mesh comes out welded, closed and outward oriented, in the input cloud's own frame and units.
  * The learned field stays available (getField()) for evaluation, saving, and re-meshing without retraining
  * (setField() + reconstruct() with setTrainingEnabled(false)).
  *
  * On a cloud of surface points (a scan; not ultrasound voxels) the mesh's vertices are then moved onto the points'
  * surface (MeshingOptions::project, getProjectionReport()): the grid field is trilinear within a point spacing.
  *
  * The mesh is closed unless the cloud is an open scan: where more than a tenth of its faces lie beyond 3 point
  * spacings of the points, it is cut back to the data (MeshingOptions::trim, getTrimReport()).
  *
  * A cloud with normals (PointNormal, PointXYZRGBNormal; pointing out of the object) gives the grid its sign from
  * them — the tangent plane of the nearest point — so an open scan is learned in seconds as a closed one is, not by
  * the network fallback (setUseNormals (false) ignores them; a volumetric reading and a network do too).
  *
  * Errors (empty or non-finite input, too few points, a normal of zero length, a bad device) throw
  * pcl_neural_sdf::ReconstructionError. */
template <typename PointInT>
class NeuralImplicitSurface : public SurfaceReconstruction<PointInT>
{
public:
  using Ptr = shared_ptr<NeuralImplicitSurface<PointInT>>;
  using ConstPtr = shared_ptr<const NeuralImplicitSurface<PointInT>>;
  using SurfaceReconstruction<PointInT>::input_;
  using SurfaceReconstruction<PointInT>::indices_;
  using SurfaceReconstruction<PointInT>::reconstruct;

  NeuralImplicitSurface ();
  ~NeuralImplicitSurface () override = default;

  std::string getClassName () const override { return "NeuralImplicitSurface"; }

  /** SurfaceReconstruction::reconstruct without its copy of the input cloud into output.cloud and its reserve of two
    * polygons a point, which the mesh replaces (7.7 M voxel centres: 124 MB copied, 371 MB reserved, for a mesh of
    * 120 000 triangles). */
  void reconstruct (PolygonMesh &output) override;

  // ---- all settings at once, and the named presets ------------------------------------------------------
  /** Replaces every setting and drops the fallback (setFallbackOptions): the learner asked for is the one used. */
  void setOptions (const pcl_neural_sdf::SdfOptions &o)
  {
    options_ = o;
    fallback_.reset ();
  }
  const pcl_neural_sdf::SdfOptions &getOptions () const { return options_; }
  /** A named preset of pcl_neural_sdf::SdfPresets (auto, grid, small_network, funsr, paper, neural_pull, scc_only,
    * adl_only) for the device set now, with its fallback; replaces every setting but the device. */
  void setPreset (const std::string &name);
  /** Options used instead when the grid field cannot be built because its reading of the cloud encloses no volume
    * at its spacing (GridOptions::cloud_kind volumetric or surface asked of an open patch; auto reads an open scan by
    * its normals, given or estimated): a network learns it. Set by the default constructor and
    * setPreset ("auto") on a CPU (SdfPresets::fallback: small_network); setOptions drops it. */
  void setFallbackOptions (const pcl_neural_sdf::SdfOptions &o) { fallback_ = std::make_shared<pcl_neural_sdf::SdfOptions> (o); }
  bool hasFallbackOptions () const { return fallback_ != nullptr; }
  /** Why the last reconstruction used the fallback options (the grid's error), or "" when it did not. */
  const std::string &getFallbackReason () const { return fallback_reason_; }
  /** The options the last reconstruction trained and meshed with: getOptions (), or the fallback's. */
  const pcl_neural_sdf::SdfOptions &getOptionsUsed () const
  {
    return fallback_reason_.empty () || !fallback_ ? options_ : *fallback_;
  }

  // ---- each concern's settings, and one setter/getter per hyperparameter ----------------------------------
#define PCL_NEURAL_SDF_PART(Name, member, Type)                                                                    \
  void set##Name (const pcl_neural_sdf::Type &v) { options_.member = v; }                                          \
  const pcl_neural_sdf::Type &get##Name () const { return options_.member; }
  PCL_NEURAL_SDF_PART (SamplingOptions, sampling, SamplingOptions)
  PCL_NEURAL_SDF_PART (LossOptions, losses, LossOptions)
  PCL_NEURAL_SDF_PART (NetworkOptions, network, NetworkOptions)
  PCL_NEURAL_SDF_PART (DiscriminatorOptions, discriminator, DiscriminatorOptions)
  PCL_NEURAL_SDF_PART (GridOptions, grid, GridOptions)
  PCL_NEURAL_SDF_PART (ScheduleOptions, schedule, ScheduleOptions)
  PCL_NEURAL_SDF_PART (MeshingOptions, meshing, MeshingOptions)
#undef PCL_NEURAL_SDF_PART
#define PCL_NEURAL_SDF_PARAM(Name, member, Type)                                                                   \
  void set##Name (Type v) { options_.member = v; }                                                                 \
  Type get##Name () const { return options_.member; }
  PCL_NEURAL_SDF_PARAM (FieldType, field, pcl_neural_sdf::FieldType)
  PCL_NEURAL_SDF_PARAM (HiddenLayers, network.hidden_layers, int)
  PCL_NEURAL_SDF_PARAM (HiddenWidth, network.hidden_width, int)
  PCL_NEURAL_SDF_PARAM (SkipLayer, network.skip_layer, int)
  PCL_NEURAL_SDF_PARAM (WeightNorm, network.weight_norm, bool)
  PCL_NEURAL_SDF_PARAM (InitRadius, network.init_radius, double)
  PCL_NEURAL_SDF_PARAM (DiscriminatorHiddenLayers, discriminator.hidden_layers, int)
  PCL_NEURAL_SDF_PARAM (DiscriminatorWidth, discriminator.width, int)
  PCL_NEURAL_SDF_PARAM (DiscriminatorLeakySlope, discriminator.leaky_slope, double)
  PCL_NEURAL_SDF_PARAM (BoundaryOnly, sampling.boundary_only, bool)
  PCL_NEURAL_SDF_PARAM (KNearest, sampling.knn_k, int)
  PCL_NEURAL_SDF_PARAM (SigmaScale, sampling.sigma_scale, double)
  PCL_NEURAL_SDF_PARAM (QueriesPerPoint, sampling.queries_per_point, int)
  PCL_NEURAL_SDF_PARAM (UniformQueries, sampling.uniform_queries, int)
  PCL_NEURAL_SDF_PARAM (InnerLattice, sampling.inner_lattice, int)
  PCL_NEURAL_SDF_PARAM (OuterLattice, sampling.outer_lattice, int)
  PCL_NEURAL_SDF_PARAM (DownsampleLimit, sampling.downsample_limit, std::size_t)
  PCL_NEURAL_SDF_PARAM (DownsampleSizes, sampling.fps_sizes, const std::vector<int> &)
  PCL_NEURAL_SDF_PARAM (DownsampleMethod, sampling.downsample_method, pcl_neural_sdf::DownsampleMethod)
  PCL_NEURAL_SDF_PARAM (SquaredPullLoss, losses.squared_pull, bool)
  PCL_NEURAL_SDF_PARAM (UseSignConsistency, losses.use_scc, bool)
  PCL_NEURAL_SDF_PARAM (UseAdversarial, losses.use_adl, bool)
  PCL_NEURAL_SDF_PARAM (LambdaSignConsistency, losses.lambda_scc, double)
  PCL_NEURAL_SDF_PARAM (LambdaSignConsistencySpacing, losses.lambda_scc_spacing, double)
  PCL_NEURAL_SDF_PARAM (LambdaAdversarial, losses.lambda_adv, double)
  PCL_NEURAL_SDF_PARAM (HalfAdversarial, losses.half_adversarial, bool)
  PCL_NEURAL_SDF_PARAM (Iterations, schedule.iterations, int)
  PCL_NEURAL_SDF_PARAM (BatchSize, schedule.batch_size, int)
  PCL_NEURAL_SDF_PARAM (BatchResidueClasses, schedule.batch_residue_classes, int)
  PCL_NEURAL_SDF_PARAM (LearningRate, schedule.learning_rate, double)
  PCL_NEURAL_SDF_PARAM (WarmupIterations, schedule.warmup_iterations, int)
  PCL_NEURAL_SDF_PARAM (DiscriminatorLearningRate, discriminator.learning_rate, double)
  PCL_NEURAL_SDF_PARAM (AdamBeta1, schedule.adam_beta1, double)
  PCL_NEURAL_SDF_PARAM (AdamBeta2, schedule.adam_beta2, double)
  PCL_NEURAL_SDF_PARAM (Seed, seed, std::uint64_t)
  PCL_NEURAL_SDF_PARAM (Device, device, const std::string &)
  PCL_NEURAL_SDF_PARAM (Threads, threads, int)
  PCL_NEURAL_SDF_PARAM (Resolution, meshing.resolution, int)
  PCL_NEURAL_SDF_PARAM (Padding, meshing.padding, double)
  PCL_NEURAL_SDF_PARAM (IsoLevel, meshing.iso_level, double)
  PCL_NEURAL_SDF_PARAM (BandFactor, meshing.band_factor, double)
  PCL_NEURAL_SDF_PARAM (CloseAtBoundary, meshing.close_at_boundary, bool)
  PCL_NEURAL_SDF_PARAM (FillCavities, meshing.fill_cavities, bool)
  PCL_NEURAL_SDF_PARAM (MinPieceVolume, meshing.min_piece_volume, double)
#undef PCL_NEURAL_SDF_PARAM

  // ---- training control and results --------------------------------------------------------------------------
  /** Called every `interval` iterations; return false to stop (the mesh is still extracted). */
  void setProgressCallback (pcl_neural_sdf::ProgressCallback cb, int interval = 10)
  {
    callback_ = std::move (cb);
    callback_interval_ = interval;
  }
  /** Whether the input's normals (a point type that has them) orient the grid's warm start; default on. */
  void setUseNormals (bool on) { use_normals_ = on; }
  bool getUseNormals () const { return use_normals_; }
  /** When false, reconstruct() meshes the field set with setField() without training. */
  void setTrainingEnabled (bool on) { train_ = on; }
  bool getTrainingEnabled () const { return train_; }
  void setField (const pcl_neural_sdf::SdfField &f) { field_ = f; }
  const pcl_neural_sdf::SdfField &getField () const { return field_; }
  const pcl_neural_sdf::TrainingReport &getTrainingReport () const { return training_report_; }
  const pcl_neural_sdf::SdfMesher::Report &getMeshingReport () const { return meshing_report_; }
  /** What the last reconstruction trimmed (MeshingOptions::trim); faces_removed = 0 when it kept the mesh whole. */
  const pcl_neural_sdf::MeshTrimReport &getTrimReport () const { return trim_report_; }
  /** What the last reconstruction's projection onto the points did (MeshingOptions::project); vertices_moved = 0 where
    * it kept the field's mesh. */
  const pcl_neural_sdf::MeshProjectionReport &getProjectionReport () const { return projection_report_; }
  double getMeshingSeconds () const { return meshing_s_; }

protected:
  void performReconstruction (PolygonMesh &output) override;
  void performReconstruction (PointCloud<PointInT> &points, std::vector<Vertices> &polygons) override;

private:
  /** The input (with indices) as an N×3 matrix; throws on NaN/Inf. */
  pcl_neural_sdf::PointMatrix inputMatrix () const;
  /** The input's normals (with indices) as an N×3 matrix, or none: a type without normals, or setUseNormals (false). */
  pcl_neural_sdf::PointMatrix inputNormals () const;

  pcl_neural_sdf::SdfOptions options_;
  std::shared_ptr<const pcl_neural_sdf::SdfOptions> fallback_;
  std::string fallback_reason_;
  pcl_neural_sdf::ProgressCallback callback_;
  int callback_interval_ = 10;
  bool train_ = true;
  bool use_normals_ = true;
  pcl_neural_sdf::SdfField field_;
  pcl_neural_sdf::TrainingReport training_report_;
  pcl_neural_sdf::SdfMesher::Report meshing_report_;
  pcl_neural_sdf::MeshTrimReport trim_report_;
  pcl_neural_sdf::MeshProjectionReport projection_report_;
  double meshing_s_ = 0;
};
} // namespace pcl

namespace pcl_neural_sdf
{
/** The error every reconstruction failure throws: a one-line message naming the problem. */
class ReconstructionError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/** The marching cubes' cells along the padded box's largest side: o.resolution, raised to padded_extent / o.max_cell
  * (at most 2048) where o.max_cell > 0 and that is more; input units. */
int meshingResolution (const MeshingOptions &o, double padded_extent);

/** Meshes a learned field over the bounding box of its training cloud grown by options.meshing.padding × its largest
  * extent on each side, with the mesher settings of `options` (resolution and max_cell: meshingResolution, iso_level
  * in input units, band_factor, close_at_boundary); vertices in the input frame. What NeuralImplicitSurface calls;
  * use it to re-mesh a loaded field. Throws ReconstructionError. */
void meshField (const SdfField &field, const SdfOptions &options, pcl::PolygonMesh &mesh,
                SdfMesher::Report *report = nullptr);

/** MeshingOptions::trim applied to a mesh of `field` learned from `points` (input frame): faces farther than
  * options.trim_distance × the field's point spacing from every point are removed — always (On), never (Off), or
  * where they are more than a tenth of the faces (Automatic). The report's faces_removed is 0 where the mesh is kept
  * whole. Throws ReconstructionError where trimming would leave nothing. */
MeshTrimReport trimToData (const SdfField &field, const MeshingOptions &options, const PointMatrix &points,
                           pcl::PolygonMesh &mesh);

/** MeshingOptions::project applied to a mesh learned from `points` (input frame) by the training `training` reports:
  * projectMeshOntoPoints always (On), never (Off), or for a cloud the grid read as surface points
  * (TrainingReport::surfacePoints; Automatic). The report's vertices_moved is 0 where the mesh is kept. */
MeshProjectionReport projectToData (const MeshingOptions &options, const TrainingReport &training, int threads,
                                    const PointMatrix &points, pcl::PolygonMesh &mesh);
} // namespace pcl_neural_sdf

#ifdef PCL_NO_PRECOMPILE
#include <pcl_neural_sdf/surface/impl/neural_implicit_surface.hpp>
#endif
