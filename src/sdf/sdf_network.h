// Internal: the LibTorch modules of the learner. Never included by public headers.
#pragma once

#include <pcl_neural_sdf/sdf/sdf_options.h>

#include <torch/torch.h>

#include <map>
#include <memory>
#include <string>

namespace pcl_neural_sdf
{
namespace detail
{
/** Any field architecture the trainer can learn: x (N,3) normalised → sdf (N,1). The losses and the sampling
  * only see this interface, so a grid-encoded field can stand beside the MLP. */
class SdfModel : public torch::nn::Module
{
public:
  virtual torch::Tensor forward (const torch::Tensor &x) = 0;
  /** Architecture description written to saved fields, enough to rebuild an empty model. */
  virtual std::map<std::string, std::string> architecture () const = 0;
};

/** Linear layer with optional weight normalisation w = g·v/‖v‖ (row-wise), as torch.nn.utils.network.weight_norm. */
class WeightNormLinearImpl : public torch::nn::Module
{
public:
  WeightNormLinearImpl (int in, int out, bool weight_norm);
  torch::Tensor forward (const torch::Tensor &x);
  torch::Tensor weight () const;
  /** Sets v (and g = ‖v‖ row-wise, so the effective weight equals v) and the bias. */
  void reset (const torch::Tensor &v, const torch::Tensor &b);

  torch::Tensor v, g, b;
  bool use_weight_norm;
};
TORCH_MODULE (WeightNormLinear);

/** The reference SDF network: 3 → L×W ReLU → 1, skip at one layer, geometric init to a sphere. */
class MlpSdf : public SdfModel
{
public:
  MlpSdf (int hidden_layers, int width, int skip_layer, bool weight_norm, double init_radius);
  torch::Tensor forward (const torch::Tensor &x) override;
  std::map<std::string, std::string> architecture () const override;
  /** The geometric initialisation; draws from the global torch generator. */
  void geometricInit (double init_radius);

private:
  int hidden_layers_, width_, skip_layer_;
  bool weight_norm_;
  std::vector<WeightNormLinear> layers_;
};

/** The OSC-ADL discriminator: 1 → L×W LeakyReLU → 1, a sigmoid at the end; or, `critic` (the hinge game), no sigmoid
  * and every layer's weight divided by its largest singular value (spectral normalisation, one power iteration per
  * forward as Miyato et al. 2018), so D is 1-Lipschitz in s. */
class Discriminator : public torch::nn::Module
{
public:
  Discriminator (int hidden_layers, int width, double leaky_slope, DiscriminatorInit init = DiscriminatorInit::Reference,
                 bool critic = false);
  torch::Tensor forward (const torch::Tensor &s);
  /** Layer l's weight as forward applies it (spectrally normalised for a critic, without advancing the iteration). */
  torch::Tensor effectiveWeight (std::size_t l) const;

private:
  double slope_;
  bool critic_;
  std::vector<torch::nn::Linear> layers_;
  std::vector<torch::Tensor> u_;  ///< per layer: the power iteration's left singular vector estimate (critic only)
};

/** Builds an SDF model from options (training) or from a saved architecture map (loading). */
std::shared_ptr<SdfModel> makeSdfModel (const SdfOptions &options);
std::shared_ptr<SdfModel> makeSdfModel (const std::map<std::string, std::string> &architecture);

/** Parses "cpu", "cuda", "cuda:N"; throws std::runtime_error when CUDA is asked for but not available. */
torch::Device parseDevice (const std::string &name);

/** Sets LibTorch's intra-op threads and the BLAS threads so their product stays within the cores. */
void configureThreads (int threads);

} // namespace detail
} // namespace pcl_neural_sdf
