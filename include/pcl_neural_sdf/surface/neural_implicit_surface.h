#pragma once

#include <pcl_neural_sdf/meshing/sdf_mesher.h>
#include <pcl_neural_sdf/sdf/neural_sdf_field.h>
#include <pcl_neural_sdf/sdf/neural_sdf_options.h>
#include <pcl_neural_sdf/sdf/neural_sdf_trainer.h>

#include <pcl/surface/reconstruction.h>
#include <pcl/pcl_exports.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace pcl
{
/** \brief Neural implicit surface reconstruction of a (volumetric) point cloud: learns a signed distance
  * field with the pull loss, the sign consistency constraint and the on-surface adversarial constraint
  * (Chen et al., "Neural Implicit Surface Reconstruction for Freehand 3D Ultrasound Volumetric Point Clouds
  * with Geometric Constraints"), then extracts its zero level set with marching cubes.
  *
  * The mesh comes out welded, closed and outward oriented, in the input cloud's own frame and units.
  * The learned field stays available (getField()) for evaluation, saving, and re-meshing without retraining
  * (setField() + reconstruct() with setTrainingEnabled(false)).
  *
  * Errors (empty or non-finite input, too few points, a bad device) throw pcl_neural_sdf::ReconstructionError.
  * Normals of PointNormal input are ignored. */
template <typename PointInT>
class NeuralImplicitSurface : public SurfaceReconstruction<PointInT>
{
public:
  using Ptr = shared_ptr<NeuralImplicitSurface<PointInT>>;
  using ConstPtr = shared_ptr<const NeuralImplicitSurface<PointInT>>;
  using SurfaceReconstruction<PointInT>::input_;
  using SurfaceReconstruction<PointInT>::indices_;

  NeuralImplicitSurface ();
  ~NeuralImplicitSurface () override = default;

  std::string getClassName () const override { return "NeuralImplicitSurface"; }

  // ---- all settings at once, and the named presets ------------------------------------------------------
  /** Replaces every setting and drops the fallback (setFallbackOptions): the learner asked for is the one used. */
  void setOptions (const pcl_neural_sdf::NeuralSdfOptions &o)
  {
    options_ = o;
    fallback_.reset ();
  }
  const pcl_neural_sdf::NeuralSdfOptions &getOptions () const { return options_; }
  /** auto (the default: grid on a CPU, falling back to fast where the cloud encloses no volume), grid, fast, funsr
    * (the reference code), paper, neural_pull, scc_only, adl_only. Replaces every setting; set the device after it
    * (auto resolves for the default device, the CPU). */
  void setPreset (const std::string &name);
  /** Options used instead when the grid field cannot be built because the cloud encloses no volume at its spacing
    * (a surface scan with holes, an open patch): a network learns it. Set by the default constructor and
    * setPreset ("auto") on a CPU (preset fast); setOptions drops it. */
  void setFallbackOptions (const pcl_neural_sdf::NeuralSdfOptions &o) { fallback_ = std::make_shared<pcl_neural_sdf::NeuralSdfOptions> (o); }
  bool hasFallbackOptions () const { return fallback_ != nullptr; }
  /** Why the last reconstruction used the fallback options (the grid's error), or "" when it did not. */
  const std::string &getFallbackReason () const { return fallback_reason_; }
  /** The options the last reconstruction trained and meshed with: getOptions (), or the fallback's. */
  const pcl_neural_sdf::NeuralSdfOptions &getOptionsUsed () const
  {
    return fallback_reason_.empty () || !fallback_ ? options_ : *fallback_;
  }

  // ---- one setter/getter per hyperparameter ---------------------------------------------------------------
#define PCL_NEURAL_SDF_PARAM(Name, member, Type)                                                                   \
  void set##Name (Type v) { options_.member = v; }                                                                 \
  Type get##Name () const { return options_.member; }
  PCL_NEURAL_SDF_PARAM (HiddenLayers, hidden_layers, int)
  PCL_NEURAL_SDF_PARAM (HiddenWidth, hidden_width, int)
  PCL_NEURAL_SDF_PARAM (SkipLayer, skip_layer, int)
  PCL_NEURAL_SDF_PARAM (WeightNorm, weight_norm, bool)
  PCL_NEURAL_SDF_PARAM (InitRadius, init_radius, double)
  PCL_NEURAL_SDF_PARAM (DiscriminatorHiddenLayers, disc_hidden_layers, int)
  PCL_NEURAL_SDF_PARAM (DiscriminatorWidth, disc_width, int)
  PCL_NEURAL_SDF_PARAM (DiscriminatorLeakySlope, disc_leaky_slope, double)
  PCL_NEURAL_SDF_PARAM (BoundaryOnly, boundary_only, bool)
  PCL_NEURAL_SDF_PARAM (KNearest, knn_k, int)
  PCL_NEURAL_SDF_PARAM (SigmaScale, sigma_scale, double)
  PCL_NEURAL_SDF_PARAM (QueriesPerPoint, queries_per_point, int)
  PCL_NEURAL_SDF_PARAM (UniformQueries, uniform_queries, int)
  PCL_NEURAL_SDF_PARAM (InnerLattice, inner_lattice, int)
  PCL_NEURAL_SDF_PARAM (OuterLattice, outer_lattice, int)
  PCL_NEURAL_SDF_PARAM (DownsampleLimit, downsample_limit, std::size_t)
  PCL_NEURAL_SDF_PARAM (DownsampleSizes, fps_sizes, const std::vector<int> &)
  PCL_NEURAL_SDF_PARAM (DownsampleMethod, downsample_method, pcl_neural_sdf::DownsampleMethod)
  PCL_NEURAL_SDF_PARAM (SquaredPullLoss, squared_pull, bool)
  PCL_NEURAL_SDF_PARAM (UseSignConsistency, use_scc, bool)
  PCL_NEURAL_SDF_PARAM (UseAdversarial, use_adl, bool)
  PCL_NEURAL_SDF_PARAM (LambdaSignConsistency, lambda_scc, double)
  PCL_NEURAL_SDF_PARAM (LambdaSignConsistencySpacing, lambda_scc_spacing, double)
  PCL_NEURAL_SDF_PARAM (LambdaAdversarial, lambda_adv, double)
  PCL_NEURAL_SDF_PARAM (HalfAdversarial, half_adversarial, bool)
  PCL_NEURAL_SDF_PARAM (Iterations, iterations, int)
  PCL_NEURAL_SDF_PARAM (BatchSize, batch_size, int)
  PCL_NEURAL_SDF_PARAM (BatchResidueClasses, batch_residue_classes, int)
  PCL_NEURAL_SDF_PARAM (LearningRate, learning_rate, double)
  PCL_NEURAL_SDF_PARAM (WarmupIterations, warmup_iterations, int)
  PCL_NEURAL_SDF_PARAM (DiscriminatorLearningRate, disc_learning_rate, double)
  PCL_NEURAL_SDF_PARAM (AdamBeta1, adam_beta1, double)
  PCL_NEURAL_SDF_PARAM (AdamBeta2, adam_beta2, double)
  PCL_NEURAL_SDF_PARAM (Seed, seed, std::uint64_t)
  PCL_NEURAL_SDF_PARAM (Device, device, const std::string &)
  PCL_NEURAL_SDF_PARAM (Threads, threads, int)
  PCL_NEURAL_SDF_PARAM (Resolution, resolution, int)
  PCL_NEURAL_SDF_PARAM (Padding, padding, double)
  PCL_NEURAL_SDF_PARAM (IsoLevel, iso_level, double)
  PCL_NEURAL_SDF_PARAM (BandFactor, band_factor, double)
  PCL_NEURAL_SDF_PARAM (CloseAtBoundary, close_at_boundary, bool)
  PCL_NEURAL_SDF_PARAM (FillCavities, fill_cavities, bool)
  PCL_NEURAL_SDF_PARAM (MinPieceVolume, min_piece_volume, double)
#undef PCL_NEURAL_SDF_PARAM

  // ---- training control and results --------------------------------------------------------------------------
  /** Called every `interval` iterations; return false to stop (the mesh is still extracted). */
  void setProgressCallback (pcl_neural_sdf::ProgressCallback cb, int interval = 10)
  {
    callback_ = std::move (cb);
    callback_interval_ = interval;
  }
  /** When false, reconstruct() meshes the field set with setField() without training. */
  void setTrainingEnabled (bool on) { train_ = on; }
  bool getTrainingEnabled () const { return train_; }
  void setField (const pcl_neural_sdf::NeuralSdfField &f) { field_ = f; }
  const pcl_neural_sdf::NeuralSdfField &getField () const { return field_; }
  const pcl_neural_sdf::TrainingReport &getTrainingReport () const { return training_report_; }
  const pcl_neural_sdf::SdfMesher::Report &getMeshingReport () const { return meshing_report_; }
  double getMeshingSeconds () const { return meshing_s_; }

protected:
  void performReconstruction (PolygonMesh &output) override;
  void performReconstruction (PointCloud<PointInT> &points, std::vector<Vertices> &polygons) override;

private:
  /** The input (with indices) as an N×3 matrix; throws on NaN/Inf. */
  pcl_neural_sdf::PointMatrix inputMatrix () const;

  pcl_neural_sdf::NeuralSdfOptions options_;
  std::shared_ptr<const pcl_neural_sdf::NeuralSdfOptions> fallback_;
  std::string fallback_reason_;
  pcl_neural_sdf::ProgressCallback callback_;
  int callback_interval_ = 10;
  bool train_ = true;
  pcl_neural_sdf::NeuralSdfField field_;
  pcl_neural_sdf::TrainingReport training_report_;
  pcl_neural_sdf::SdfMesher::Report meshing_report_;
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

/** Meshes a learned field over the bounding box of its training cloud grown by options.padding × its largest
  * extent on each side, with the mesher settings of `options` (resolution, iso_level in input units, band_factor,
  * close_at_boundary); vertices in the input frame. What NeuralImplicitSurface calls; use it to re-mesh a loaded
  * field. Throws ReconstructionError. */
void meshField (const NeuralSdfField &field, const NeuralSdfOptions &options, pcl::PolygonMesh &mesh,
                SdfMesher::Report *report = nullptr);
} // namespace pcl_neural_sdf

#ifdef PCL_NO_PRECOMPILE
#include <pcl_neural_sdf/surface/impl/neural_implicit_surface.hpp>
#endif
