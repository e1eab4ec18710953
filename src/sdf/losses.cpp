#include "sdf/losses.h"

namespace pcl_neural_sdf
{
namespace detail
{
torch::Tensor
sdfGradient (const torch::Tensor &s, const torch::Tensor &q, bool create_graph)
{
  return torch::autograd::grad ({s}, {q}, {torch::ones_like (s)}, create_graph, create_graph)[0];
}

torch::Tensor
projectQueries (const torch::Tensor &q, const torch::Tensor &s, const torch::Tensor &grad)
{
  // F.normalize semantics: a zero gradient does not produce NaN.
  const torch::Tensor n = grad / grad.norm (2, 1, true).clamp_min (1e-12);
  return q - s * n;
}

torch::Tensor
pullLoss (const torch::Tensor &q_proj, const torch::Tensor &t, bool squared)
{
  const torch::Tensor d = q_proj - t;
  return squared ? d.pow (2).sum (1).mean () : d.norm (2, 1).mean ();
}

torch::Tensor
signConsistencyLoss (const torch::Tensor &grad, const torch::Tensor &q_proj, const torch::Tensor &t)
{
  const torch::Tensor dir = q_proj - t;
  const auto cos = torch::nn::functional::cosine_similarity (
      grad, dir, torch::nn::functional::CosineSimilarityFuncOptions ().dim (1).eps (1e-8));
  return (1.0 - cos).mean ();
}

torch::Tensor
discriminatorLoss (const torch::Tensor &d_real, const torch::Tensor &d_fake, bool half)
{
  const torch::Tensor l = (d_real - 1.0).pow (2).mean () + d_fake.pow (2).mean ();
  return half ? 0.5 * l : l;
}

torch::Tensor
generatorAdversarialLoss (const torch::Tensor &d_fake, bool half)
{
  const torch::Tensor l = (d_fake - 1.0).pow (2).mean ();
  return half ? 0.5 * l : l;
}

torch::Tensor
hingeCriticLoss (const torch::Tensor &d_real, const torch::Tensor &d_fake)
{
  return torch::relu (1.0 - d_real).mean () + torch::relu (1.0 + d_fake).mean ();
}

torch::Tensor
hingeGeneratorLoss (const torch::Tensor &d_fake)
{
  return -d_fake.mean ();
}

} // namespace detail
} // namespace pcl_neural_sdf
