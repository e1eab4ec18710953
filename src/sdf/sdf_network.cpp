#include "sdf/sdf_network.h"
#include "sdf/grid_sdf.h"

#include <dlfcn.h>
#include <malloc.h>

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <thread>

namespace pcl_neural_sdf
{
namespace detail
{
// ---- layers ---------------------------------------------------------------------------------------

WeightNormLinearImpl::WeightNormLinearImpl (int in, int out, bool weight_norm) : use_weight_norm (weight_norm)
{
  v = register_parameter ("v", torch::empty ({out, in}));
  if (use_weight_norm)
    g = register_parameter ("g", torch::ones ({out, 1}));
  b = register_parameter ("b", torch::zeros ({out}));
  // PyTorch's default Linear init; the SDF network overrides it with the geometric init.
  torch::NoGradGuard ng;
  const double bound = 1.0 / std::sqrt (double (in));
  v.uniform_ (-bound, bound);
  reset (v.clone (), b.clone ().uniform_ (-bound, bound));
}

torch::Tensor
WeightNormLinearImpl::weight () const
{
  if (!use_weight_norm)
    return v;
  return v * (g / v.norm (2, 1, true));
}

torch::Tensor
WeightNormLinearImpl::forward (const torch::Tensor &x)
{
  return torch::addmm (b, x, weight ().t ());
}

void
WeightNormLinearImpl::reset (const torch::Tensor &new_v, const torch::Tensor &new_b)
{
  torch::NoGradGuard ng;
  v.copy_ (new_v);
  b.copy_ (new_b);
  if (use_weight_norm)
    g.copy_ (v.norm (2, 1, true));
}

// ---- the SDF MLP ----------------------------------------------------------------------------------

MlpSdf::MlpSdf (int hidden_layers, int width, int skip_layer, bool weight_norm, double init_radius)
  : hidden_layers_ (hidden_layers), width_ (width), skip_layer_ (skip_layer), weight_norm_ (weight_norm)
{
  // dims = [3, width × hidden_layers, 1]; layer l maps dims[l] → dims[l+1] (minus 3 before the skip).
  for (int l = 0; l <= hidden_layers; ++l)
  {
    const int in = (l == 0) ? 3 : width;
    int out = (l == hidden_layers) ? 1 : width;
    if (l + 1 == skip_layer)
      out = width - 3;
    layers_.push_back (register_module ("lin" + std::to_string (l), WeightNormLinear (in, out, weight_norm)));
  }
  geometricInit (init_radius);
}

void
MlpSdf::geometricInit (double init_radius)
{
  torch::NoGradGuard ng;
  for (std::size_t l = 0; l < layers_.size (); ++l)
  {
    auto &lin = layers_[l];
    const auto out = lin->v.size (0), in = lin->v.size (1);
    torch::Tensor v = torch::empty ({out, in}), b = torch::zeros ({out});
    if (l + 1 == layers_.size ())
    {
      v.normal_ (std::sqrt (M_PI) / std::sqrt (double (in)), 1e-4);
      b.fill_ (-init_radius);
    }
    else
      v.normal_ (0.0, std::sqrt (2.0) / std::sqrt (double (out)));
    lin->reset (v, b);
  }
}

torch::Tensor
MlpSdf::forward (const torch::Tensor &input)
{
  static const double inv_sqrt2 = 1.0 / std::sqrt (2.0);
  torch::Tensor x = input;
  for (std::size_t l = 0; l < layers_.size (); ++l)
  {
    if (static_cast<int> (l) == skip_layer_)
      x = torch::cat ({x, input}, 1) * inv_sqrt2;
    x = layers_[l]->forward (x);
    if (l + 1 < layers_.size ())
      x = torch::relu (x);
  }
  return x;
}

std::map<std::string, std::string>
MlpSdf::architecture () const
{
  return {{"type", "mlp"},
          {"hidden_layers", std::to_string (hidden_layers_)},
          {"hidden_width", std::to_string (width_)},
          {"skip_layer", std::to_string (skip_layer_)},
          {"weight_norm", weight_norm_ ? "1" : "0"}};
}

// ---- the discriminator ----------------------------------------------------------------------------

Discriminator::Discriminator (int hidden_layers, int width, double leaky_slope, DiscriminatorInit init, bool critic)
  : slope_ (leaky_slope), critic_ (critic)
{
  torch::NoGradGuard ng;
  for (int l = 0; l <= hidden_layers; ++l)
  {
    const int in = (l == 0) ? 1 : width, out = (l == hidden_layers) ? 1 : width;
    auto lin = register_module ("fc" + std::to_string (l + 1), torch::nn::Linear (in, out));
    layers_.push_back (lin);
    if (critic_)
    {
      // Drawn from the global generator after the layer's own init, so a seed fixes it.
      torch::Tensor u = torch::randn ({out});
      u_.push_back (register_buffer ("u" + std::to_string (l + 1), u / u.norm ()));
    }
    if (init == DiscriminatorInit::Default)
      continue;
    // The reference's geometric init: fc1–3 W ~ N(0, √2/√width), b = −0.5; fc4 W ~ N(√π, 1e-4), b = −0.5.
    if (l == hidden_layers)
      lin->weight.normal_ (std::sqrt (M_PI), 1e-4);
    else
      lin->weight.normal_ (0.0, std::sqrt (2.0) / std::sqrt (double (width)));
    lin->bias.fill_ (-0.5);
  }
}

namespace
{
/** The power iteration's right singular vector estimate v = Wᵀu / ‖Wᵀu‖ (no gradient). */
torch::Tensor
rightSingularVector (const torch::Tensor &w, const torch::Tensor &u)
{
  torch::NoGradGuard ng;
  const torch::Tensor v = torch::mv (w.t (), u);
  return v / (v.norm () + 1e-12);
}
} // namespace

torch::Tensor
Discriminator::effectiveWeight (std::size_t l) const
{
  const torch::Tensor &w = layers_[l]->weight;
  if (!critic_)
    return w;
  const torch::Tensor v = rightSingularVector (w, u_[l]);
  // σ = uᵀWv, differentiated through W only (u and v are constants), as torch.nn.utils.spectral_norm; u is copied
  // because the next forward's power iteration updates it in place while this graph still needs it.
  return w / torch::dot (u_[l].clone (), torch::mv (w, v));
}

torch::Tensor
Discriminator::forward (const torch::Tensor &s)
{
  torch::Tensor x = s;
  for (std::size_t l = 0; l < layers_.size (); ++l)
  {
    if (critic_)
    {
      {
        // One power-iteration step: u ← W v / ‖W v‖ with v = Wᵀu / ‖Wᵀu‖.
        torch::NoGradGuard ng;
        const torch::Tensor &w = layers_[l]->weight;
        const torch::Tensor u = torch::mv (w, rightSingularVector (w, u_[l]));
        u_[l].copy_ (u / (u.norm () + 1e-12));
      }
      x = torch::nn::functional::linear (x, effectiveWeight (l), layers_[l]->bias);
    }
    else
      x = layers_[l]->forward (x);
    if (l + 1 < layers_.size ())
      x = torch::leaky_relu (x, slope_);
    else if (!critic_)
      x = torch::sigmoid (x);
  }
  return x;
}

// ---- factories and runtime ------------------------------------------------------------------------

std::shared_ptr<SdfModel>
makeSdfModel (const SdfOptions &o)
{
  return std::make_shared<MlpSdf> (o.network.hidden_layers, o.network.hidden_width, o.network.skip_layer, o.network.weight_norm, o.network.init_radius);
}

std::shared_ptr<SdfModel>
makeSdfModel (const std::map<std::string, std::string> &a)
{
  auto get = [&] (const std::string &k) {
    auto it = a.find (k);
    if (it == a.end ())
      throw std::runtime_error ("field architecture lacks '" + k + "'");
    return it->second;
  };
  // Whole numbers in a stated range, or an error naming the key (std::stoi would take "12abc" and overflow).
  auto integer = [&] (const std::string &k, long lo, long hi) {
    const std::string v = get (k);
    char *end = nullptr;
    const long x = std::strtol (v.c_str (), &end, 10);
    if (v.empty () || *end != '\0' || x < lo || x > hi)
      throw std::runtime_error ("field architecture: " + k + " '" + v + "' is not a whole number in [" + std::to_string (lo) +
                                ", " + std::to_string (hi) + "]");
    return int (x);
  };
  if (get ("type") == "grid")
    return makeGridSdf (a);
  if (get ("type") != "mlp")
    throw std::runtime_error ("unknown field architecture '" + get ("type") + "'");
  return std::make_shared<MlpSdf> (integer ("hidden_layers", 1, 64), integer ("hidden_width", 1, 4096),
                                   integer ("skip_layer", -1000000, 64), get ("weight_norm") == "1", 0.5);
}

torch::Device
parseDevice (const std::string &name)
{
  if (name == "cpu")
    return torch::Device (torch::kCPU);
  if (name.rfind ("cuda", 0) == 0)
  {
    if (!torch::cuda::is_available ())
      throw std::runtime_error ("device '" + name + "' requested, but this LibTorch has no CUDA or no GPU is visible");
    return torch::Device (name);
  }
  throw std::runtime_error ("unknown device '" + name + "' (use cpu, cuda or cuda:N)");
}

void
configureThreads (int threads)
{
  const int cores = std::max (1u, std::thread::hardware_concurrency ());
  const int n = threads > 0 ? threads : cores;
  // Every training step allocates and frees the same few-MB activations; glibc would hand them back to the
  // kernel each time and page-fault them in again (a measurable share of a step). Keep them in the heap.
  static const bool heap_tuned = [] {
    mallopt (M_MMAP_THRESHOLD, 32 << 20);
    mallopt (M_TRIM_THRESHOLD, 1 << 30);
    return true;
  }();
  (void) heap_tuned;
  // The GEMMs are where the time goes, and OpenBLAS threads them. LibTorch's own OpenMP pool spins after each
  // elementwise op and starves OpenBLAS's threads: LibTorch 1 × BLAS all was the fastest split measured, both
  // threaded the slowest (docs/changelog.md, "The CPU fast path"). So BLAS gets the threads, LibTorch one.
  // PCL_NEURAL_SDF_TORCH_THREADS / PCL_NEURAL_SDF_BLAS_THREADS override this for experiments.
  int torch_threads = 1, blas_threads = n;
  if (const char *e = std::getenv ("PCL_NEURAL_SDF_TORCH_THREADS"))
    torch_threads = std::max (1, std::atoi (e));
  if (const char *e = std::getenv ("PCL_NEURAL_SDF_BLAS_THREADS"))
    blas_threads = std::max (1, std::atoi (e));
  torch::set_num_threads (torch_threads);
  using SetThreads = void (*) (int);
  if (auto f = reinterpret_cast<SetThreads> (dlsym (RTLD_DEFAULT, "openblas_set_num_threads")))
    f (blas_threads);
}
} // namespace detail
} // namespace pcl_neural_sdf
