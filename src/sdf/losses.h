// Internal: the loss terms of the method (pull, SCC, adversarial), as free functions so each can be tested on hand-computed inputs.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
/** A batch's row indices as an int64 tensor on `device` for index_select. On the CPU it shares `idx`'s memory (no copy):
  * keep `idx` unchanged until the step that uses it is done. */
inline torch::Tensor
indexTensor (std::vector<std::int64_t> &idx, const torch::Device &device)
{
  return torch::from_blob (idx.data (), {std::int64_t (idx.size ())}, torch::kInt64).to (device);
}

/** q′ = q − s·∇f/‖∇f‖ (Eq. 3). */
torch::Tensor projectQueries (const torch::Tensor &q, const torch::Tensor &s, const torch::Tensor &grad);

/** mean ‖q′ − t‖ (reference code) or mean ‖q′ − t‖² (paper Eq. 4). */
torch::Tensor pullLoss (const torch::Tensor &q_proj, const torch::Tensor &t, bool squared);

/** mean 1 − cos(∇f, (q′−t)/‖q′−t‖) (Eq. 5). */
torch::Tensor signConsistencyLoss (const torch::Tensor &grad, const torch::Tensor &q_proj, const torch::Tensor &t);

/** Least-squares discriminator loss: mean (D(real) − 1)² + mean D(fake)², times ½ when `half`. */
torch::Tensor discriminatorLoss (const torch::Tensor &d_real, const torch::Tensor &d_fake, bool half);

/** Least-squares generator loss: mean (D(fake) − 1)², times ½ when `half`. */
torch::Tensor generatorAdversarialLoss (const torch::Tensor &d_fake, bool half);

/** Hinge critic loss: mean relu(1 − D(real)) + mean relu(1 + D(fake)). */
torch::Tensor hingeCriticLoss (const torch::Tensor &d_real, const torch::Tensor &d_fake);

/** The hinge game's generator loss: −mean D(fake). */
torch::Tensor hingeGeneratorLoss (const torch::Tensor &d_fake);

/** ∇f at q with a graph for the double backward (q must require grad). */
torch::Tensor sdfGradient (const torch::Tensor &s, const torch::Tensor &q, bool create_graph);

} // namespace detail
} // namespace pcl_neural_sdf
