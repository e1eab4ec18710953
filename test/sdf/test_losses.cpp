// Each loss term and network piece against hand-computed values.
#include "sdf/losses.h"
#include "sdf/sdf_network.h"

#include <gtest/gtest.h>

using namespace pcl_neural_sdf::detail;

namespace
{
torch::Tensor
rows (std::initializer_list<std::initializer_list<float>> r)
{
  std::vector<float> flat;
  std::int64_t n = 0, m = 0;
  for (auto row : r)
  {
    m = static_cast<std::int64_t> (row.size ());
    flat.insert (flat.end (), row.begin (), row.end ());
    ++n;
  }
  return torch::from_blob (flat.data (), {n, m}, torch::kFloat32).clone ();
}
} // namespace

TEST (Losses, ProjectionMovesAlongTheNormalisedGradient)
{
  // q' = q − s·∇f/‖∇f‖: q = (1,0,0), s = 0.5, ∇f = (2,0,0) → (0.5,0,0); q = (0,1,0), s = −1, ∇f = (0,0,3) → (0,1,1).
  const auto q = rows ({{1, 0, 0}, {0, 1, 0}});
  const auto s = rows ({{0.5f}, {-1.f}});
  const auto g = rows ({{2, 0, 0}, {0, 0, 3}});
  const auto p = projectQueries (q, s, g);
  EXPECT_TRUE (torch::allclose (p, rows ({{0.5f, 0, 0}, {0, 1, 1}})));
  // A zero gradient leaves the query where it is instead of producing NaN.
  const auto p0 = projectQueries (rows ({{1, 2, 3}}), rows ({{0.3f}}), rows ({{0, 0, 0}}));
  EXPECT_TRUE (torch::allclose (p0, rows ({{1, 2, 3}})));
}

TEST (Losses, PullLossIsTheMeanDistanceOrSquaredDistance)
{
  const auto qp = rows ({{0.5f, 0, 0}, {0, 0, 0}});
  const auto t = rows ({{0, 0, 0}, {0, 3, 4}});
  EXPECT_NEAR (pullLoss (qp, t, false).item<double> (), (0.5 + 5.0) / 2, 1e-6);
  EXPECT_NEAR (pullLoss (qp, t, true).item<double> (), (0.25 + 25.0) / 2, 1e-5);
}

TEST (Losses, SignConsistencyIsOneMinusCosine)
{
  // Parallel → 0, perpendicular → 1, opposite → 2.
  const auto g = rows ({{1, 0, 0}, {1, 0, 0}, {0, 2, 0}});
  const auto qp = rows ({{0.5f, 0, 0}, {0, -3, -4}, {0, -1, 0}});
  const auto t = rows ({{0, 0, 0}, {0, 0, 0}, {0, 0, 0}});
  EXPECT_NEAR (signConsistencyLoss (g, qp, t).item<double> (), (0.0 + 1.0 + 2.0) / 3, 1e-6);
}

TEST (Losses, LeastSquaresAdversarialTerms)
{
  const auto d_real = rows ({{0.2f}});
  const auto d_fake = rows ({{0.5f}, {0.1f}});
  // (0.2−1)² + mean(0.25, 0.01) = 0.64 + 0.13.
  EXPECT_NEAR (discriminatorLoss (d_real, d_fake, false).item<double> (), 0.77, 1e-6);
  EXPECT_NEAR (discriminatorLoss (d_real, d_fake, true).item<double> (), 0.385, 1e-6);
  // mean((0.5−1)², (0.1−1)²) = (0.25 + 0.81)/2.
  EXPECT_NEAR (generatorAdversarialLoss (d_fake, false).item<double> (), 0.53, 1e-6);
  EXPECT_NEAR (generatorAdversarialLoss (d_fake, true).item<double> (), 0.265, 1e-6);
}

TEST (Losses, GradientOfAnAnalyticFunctionAndItsDoubleBackward)
{
  const auto q = rows ({{1, 2, 3}, {-1, 0, 0.5f}}).requires_grad_ (true);
  const auto s = (q * q).sum (1, true);  // s = ‖q‖², ∇s = 2q
  const auto g = sdfGradient (s, q, true);
  EXPECT_TRUE (torch::allclose (g, 2 * q.detach ()));
  // d/dq Σ‖∇s‖ = d/dq Σ 2‖q‖ = 2 q/‖q‖: the graph of the gradient is differentiable.
  const auto dg = torch::autograd::grad ({g.norm (2, 1).sum ()}, {q})[0];
  EXPECT_TRUE (torch::allclose (dg, 2 * q.detach () / q.detach ().norm (2, 1, true), 1e-5, 1e-6));
}

TEST (Network, WeightNormalisationStartsAtVAndScalesWithG)
{
  torch::manual_seed (3);
  WeightNormLinear lin (3, 4, true);
  const auto x = torch::randn ({5, 3});
  const auto y0 = lin->forward (x);
  EXPECT_TRUE (torch::allclose (y0, torch::addmm (lin->b, x, lin->v.t ()), 1e-5, 1e-6));
  {
    torch::NoGradGuard ng;
    lin->g.mul_ (2.0);
  }
  EXPECT_TRUE (torch::allclose (lin->forward (x) - lin->b, 2 * (y0 - lin->b), 1e-5, 1e-5));
  // ‖w_row‖ = g whatever v's scale.
  {
    torch::NoGradGuard ng;
    lin->v.mul_ (7.0);
  }
  EXPECT_TRUE (torch::allclose (lin->weight ().norm (2, 1, true), lin->g, 1e-5, 1e-5));
}

TEST (Network, GeometricInitIsASphereOfTheInitRadius)
{
  torch::manual_seed (1);
  MlpSdf net (8, 256, 4, true, 0.5);
  // Inside the sphere negative, outside positive, roughly the signed distance.
  // Along a ray: negative inside r = 0.5, positive outside, increasing outward.
  const auto x = rows ({{0, 0, 0.05f}, {0, 0, 0.3f}, {0, 0, 0.7f}, {0, 0, 0.95f}, {0.6f, 0.6f, 0.6f}});
  const auto s = net.forward (x).reshape ({5});
  EXPECT_LT (s[0].item<float> (), 0.f);
  EXPECT_LT (s[1].item<float> (), 0.f);
  EXPECT_GT (s[2].item<float> (), 0.f);
  EXPECT_GT (s[3].item<float> (), s[2].item<float> ());
  EXPECT_GT (s[4].item<float> (), 0.f);
  EXPECT_LT (s[0].item<float> (), s[1].item<float> ());
  // Layer 3 outputs width − 3 so that concat(h, x) is width wide at the skip.
  const auto params = net.named_parameters ();
  EXPECT_EQ (params["lin3.v"].size (0), 253);
  EXPECT_EQ (params["lin4.v"].size (1), 256);
  EXPECT_EQ (params["lin8.v"].size (0), 1);
}

TEST (Network, ReferenceDiscriminatorInitIsSaturated)
{
  // Documents a property of the reference code's discriminator init: the pre-sigmoid output is about
  // −45 for any input, so D ≈ 0, both adversarial losses ≈ 1 and their gradients vanish. See docs/method.md.
  torch::manual_seed (5);
  Discriminator d (3, 256, 0.2);
  const auto s = torch::linspace (-1, 1, 11).reshape ({11, 1});
  EXPECT_LT (d.forward (s).max ().item<float> (), 1e-6f);
}

TEST (Network, DefaultDiscriminatorInitHasAGradient)
{
  // The alternative init (-disc_init default): D starts away from 0 and 1, so the adversarial term moves s.
  torch::manual_seed (5);
  Discriminator d (2, 64, 0.2, pcl_neural_sdf::DiscriminatorInit::Default);
  const auto s = torch::linspace (-1, 1, 11).reshape ({11, 1}).requires_grad_ (true);
  const auto out = d.forward (s);
  EXPECT_GT (out.min ().item<float> (), 0.05f);
  EXPECT_LT (out.max ().item<float> (), 0.95f);
  const auto g = torch::autograd::grad ({(out - 1).pow (2).mean ()}, {s})[0];
  EXPECT_GT (g.abs ().max ().item<float> (), 1e-4f);
}

TEST (Losses, HingeCriticAndGeneratorLossesByHand)
{
  // relu(1 − D(real)) + relu(1 + D(fake)): D(real) = 0.5 → 0.5; D(fake) = {−2, 0} → mean(0, 1) = 0.5. Generator −mean.
  const auto real = rows ({{0.5f}}), fake = rows ({{-2.f}, {0.f}});
  EXPECT_NEAR (hingeCriticLoss (real, fake).item<float> (), 1.0f, 1e-6f);
  EXPECT_NEAR (hingeGeneratorLoss (fake).item<float> (), 1.0f, 1e-6f);
}

TEST (Network, SpectrallyNormalisedCriticIsLipschitzAndKeepsAGradient)
{
  // The hinge game's critic (-adl_loss hinge): after the power iteration has converged every layer's weight has
  // spectral norm 1, so |D(a) − D(b)| ≤ |a − b|; trained to tell s = 0 from s = ±0.5 (fakes off the surface, in the
  // query spread's units as the trainer gives them) the generator's gradient still points every fake towards 0 —
  // unlike the sigmoid one, whose gradient vanishes once it is confident.
  torch::manual_seed (5);
  Discriminator d (2, 64, 0.2, pcl_neural_sdf::DiscriminatorInit::Default, true);
  torch::optim::Adam opt (d.parameters (), torch::optim::AdamOptions (1e-3));
  const auto real = torch::zeros ({1, 1});
  const auto fake = torch::cat ({torch::full ({50, 1}, 0.5f), torch::full ({50, 1}, -0.5f)});
  for (int i = 0; i < 300; ++i)
  {
    opt.zero_grad ();
    const auto l = hingeCriticLoss (d.forward (real), d.forward (fake));
    l.backward ();
    opt.step ();
  }
  for (int i = 0; i < 20; ++i)
    d.forward (real);  // let the power iteration catch up with the last step
  for (std::size_t l = 0; l < 3; ++l)
    EXPECT_NEAR (torch::linalg_svdvals (d.effectiveWeight (l).detach ()).max ().item<float> (), 1.0f, 1e-3f) << l;
  const auto s = torch::linspace (-1, 1, 201).reshape ({201, 1});
  const auto out = d.forward (s).detach ();
  EXPECT_LE ((out.slice (0, 1) - out.slice (0, 0, 200)).abs ().max ().item<float> (), 0.01f + 1e-5f);
  // The critic prefers 0 to both fakes, and the generator loss moves each fake towards 0.
  const auto f = fake.clone ().requires_grad_ (true);
  const auto g = torch::autograd::grad ({hingeGeneratorLoss (d.forward (f))}, {f})[0];
  EXPECT_GT (d.forward (real).item<float> (), d.forward (fake).max ().item<float> ());
  // (each of the 100 fakes gets at most 1/100: the critic is 1-Lipschitz)
  EXPECT_GT (g.slice (0, 0, 50).min ().item<float> (), 1e-4f);   // s = +0.5: gradient > 0, a step lowers s
  EXPECT_LT (g.slice (0, 50).max ().item<float> (), -1e-4f);     // s = −0.5: gradient < 0, a step raises s
  std::printf ("critic slope at +-0.5: %g %g (at most 1)\n", 100 * g[0].item<float> (), 100 * g[99].item<float> ());
}
