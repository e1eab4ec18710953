#pragma once

#include <pcl_neural_sdf/sdf/normalisation.h>

#include <cstddef>
#include <map>
#include <memory>
#include <string>

namespace pcl_neural_sdf
{
/** A learned signed distance field, of either kind (FieldType: a grid of SDF values or a network), behind one
  * interface. It outlives training: evaluate it (and its gradient) anywhere, save it, load it, and re-extract a mesh
  * at another resolution without retraining.
  *
  * Values are in the input cloud's units (normalised SDF × scale), negative inside. Copies share the
  * underlying model. The LibTorch model is hidden behind a pimpl.
  *
  * File format (".nsdf"), little-endian:
  *   line 1  "PCL_NEURAL_SDF_FIELD 1"
  *   then "key value" text lines: type ("mlp": hidden_layers, hidden_width, skip_layer, weight_norm; "grid": its
  *        dimensions, origin and cell — the architecture),
  *        centre_x/y/z, scale (the normalisation: input = normalised·scale + centre),
  *        box_min_x/y/z, box_max_x/y/z (the training cloud's bounding box, input frame),
  *        point_spacing (the training cloud's median nearest-neighbour distance, normalised; optional), num_tensors
  *   then a line "end_header"
  *   then per tensor: a text line "name ndims d0 d1 …" and prod(d) float32 values in row-major order.
  * Tensors are the model's parameters by name (lin<l>.v, lin<l>.g, lin<l>.b for the MLP; "grid" for the grid). */
class SdfField
{
public:
  SdfField ();
  ~SdfField ();
  SdfField (const SdfField &) = default;
  SdfField &operator= (const SdfField &) = default;

  bool empty () const { return !impl_; }
  const UnitBoxNormalisation &normalisation () const;
  std::map<std::string, std::string> architecture () const;
  std::string device () const;
  /** The training cloud's median nearest-neighbour distance, normalised units; 0 when unknown (a field file from
    * before it was saved). SdfOptions::min_piece_volume is in its cubes. */
  double pointSpacing () const;

  /** SDF at points given in the input frame; out has one value per row. */
  Eigen::VectorXf evaluate (const PointMatrix &points) const;
  /** SDF and its gradient (unit-free: ∂sdf/∂x in the input frame) at points in the input frame. */
  void evaluateWithGradient (const PointMatrix &points, Eigen::VectorXf &sdf, PointMatrix &gradient) const;
  /** Normalised-space evaluation for the mesher: n points xyz (row-major) → n values, normalised units. */
  void evaluateNormalised (const float *xyz, std::size_t n, float *sdf) const;

  /** Writes atomically (writeAtomically: a temporary name, then renamed); throws std::runtime_error naming the file on failure. */
  void save (const std::string &path) const;
  /** Throws std::runtime_error naming the file and the problem. */
  static SdfField load (const std::string &path, const std::string &device = "cpu");

private:
  // The LibTorch module behind it (src/sdf/sdf_field_impl.h): made and read by the trainer only.
  friend class SdfTrainer;
  struct Impl;
  explicit SdfField (std::shared_ptr<Impl> impl);
  Impl *impl () const { return impl_.get (); }
  std::shared_ptr<Impl> impl_;
};

} // namespace pcl_neural_sdf
