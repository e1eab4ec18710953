// The learned field: gradients and the .nsdf file.
#include "test_shapes.h"
#include "test_support.h"

#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/sdf/sdf_trainer.h>
#include <pcl_neural_sdf/sdf/query_sampling.h>
#include <pcl_neural_sdf/surface/neural_implicit_surface.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>

using namespace pcl_neural_sdf;
using namespace test_support;

TEST (Field, GradientMatchesFiniteDifferences)
{
  SdfOptions o = tinyOptions ();
  o.network.hidden_layers = 3;
  o.network.skip_layer = 2;
  o.schedule.iterations = 30;
  const PointMatrix cloud = test_shapes::randomPoints (400, 9, 10.f, 30.f);  // input frame, scale 20
  const SdfField f = SdfTrainer (o).train (cloud);
  const PointMatrix x = test_shapes::randomPoints (50, 4, 12.f, 28.f);
  Eigen::VectorXf s;
  PointMatrix g;
  f.evaluateWithGradient (x, s, g);
  EXPECT_LT ((s - f.evaluate (x)).cwiseAbs ().maxCoeff (), 1e-5f);
  const float eps = 1e-2f;  // input units; the field varies on the scale of the box (20)
  for (int a = 0; a < 3; ++a)
  {
    PointMatrix xp = x, xm = x;
    xp.col (a).array () += eps;
    xm.col (a).array () -= eps;
    const Eigen::VectorXf fd = (f.evaluate (xp) - f.evaluate (xm)) / (2 * eps);
    // ReLU networks are piecewise linear: a kink between x±eps can spoil a few of the 50 points.
    int agree = 0;
    for (Eigen::Index i = 0; i < x.rows (); ++i)
      agree += std::fabs (fd[i] - g (i, a)) < 2e-3f + 1e-2f * std::fabs (g (i, a));
    EXPECT_GE (agree, 47) << "axis " << a;
  }
}

/** Saves f at path, loads it back and expects the same architecture and values at random points in [lo, hi]³. */
static SdfField
expectSavedFieldLoadsTheSame (const SdfField &f, const std::string &path, float lo, float hi)
{
  f.save (path);
  const SdfField g = SdfField::load (path);
  const PointMatrix x = test_shapes::randomPoints (200, 4, lo, hi);
  EXPECT_LT ((f.evaluate (x) - g.evaluate (x)).cwiseAbs ().maxCoeff (), 1e-6f);
  EXPECT_EQ (f.architecture (), g.architecture ());
  EXPECT_EQ (f.pointSpacing (), g.pointSpacing ());  // the mesher's -min_piece is in its cubes
  return g;
}

TEST (Field, GridFieldSavesLoadsAndRefusesBadClouds)
{
  // A solid ball on a 1 mm lattice (a volumetric cloud): the grid field is negative inside, positive outside, ~0 on
  // the sphere, and survives a save / load unchanged.
  pcl::PointCloud<pcl::PointXYZ> ball;
  for (int i = -8; i <= 8; ++i)
    for (int j = -8; j <= 8; ++j)
      for (int k = -8; k <= 8; ++k)
        if (i * i + j * j + k * k <= 64)
          ball.push_back (pcl::PointXYZ (float (i) + 20.f, float (j), float (k)));
  SdfOptions o = SdfPresets::get ("grid");
  o.schedule.iterations = 100;
  const SdfField f = SdfTrainer (o).train (test_shapes::toMatrix (ball));
  EXPECT_EQ (f.architecture ().at ("type"), "grid");
  EXPECT_NEAR (f.pointSpacing () * f.normalisation ().scale, 1.0, 1e-6);  // the lattice's 1 mm, in input units
  PointMatrix probe (3, 3);
  probe << 20.f, 0.f, 0.f, 40.f, 0.f, 0.f, 20.f, 0.f, 8.5f;  // centre, far outside (beyond the grid), on the surface
  const Eigen::VectorXf s = f.evaluate (probe);
  EXPECT_LT (s[0], -2.f);  // the interior keeps its (blurred) warm start: only the boundary band is trained
  EXPECT_GT (s[1], 5.f);
  EXPECT_LT (std::fabs (s[2]), 1.f);
  const std::string path = tempPath ("grid.nsdf");
  expectSavedFieldLoadsTheSame (f, path, -15.f, 35.f);
  // A header whose grid is larger than the file: refused before anything is allocated for it.
  {
    std::ifstream in (path, std::ios::binary);
    std::string all ((std::istreambuf_iterator<char> (in)), std::istreambuf_iterator<char> ());
    const std::string key = "grid_nx " + f.architecture ().at ("grid_nx") + "\n";
    all.replace (all.find (key), key.size (), "grid_nx 60000\n");
    std::ofstream out (path + ".big", std::ios::binary);
    out << all;
  }
  try
  {
    SdfField::load (path + ".big");
    FAIL () << "an oversized grid header loaded";
  }
  catch (const std::runtime_error &e)
  {
    EXPECT_NE (std::string (e.what ()).find ("grid.nsdf.big"), std::string::npos) << e.what ();
  }
  // Continuing a grid field, and a grid of more than 2^28 nodes (two points 1 m apart at 0.01 mm): clear errors.
  EXPECT_THROW (SdfTrainer (o).train (test_shapes::toMatrix (ball), f, nullptr), std::invalid_argument);
  PointMatrix far (60, 3);
  for (int i = 0; i < 60; ++i)
    far.row (i) << float (i % 30) * 0.01f + (i < 30 ? 0.f : 1000.f), 0.f, 0.f;
  o.sampling.knn_k = 5;
  EXPECT_THROW (SdfTrainer (o).train (far), std::invalid_argument);
  std::remove (path.c_str ());
  std::remove ((path + ".big").c_str ());
}

TEST (Field, SaveLoadRoundTripAndCorruptFiles)
{
  const PointMatrix cloud = test_shapes::randomPoints (300, 2, -5.f, 5.f);
  const SdfField f = SdfTrainer (tinyOptions ()).train (cloud);
  const std::string path = tempPath ("field.nsdf");
  const SdfField g = expectSavedFieldLoadsTheSame (f, path, -6.f, 6.f);
  EXPECT_NEAR (g.normalisation ().scale, f.normalisation ().scale, 1e-12);
  EXPECT_LT ((g.normalisation ().box_max - f.normalisation ().box_max).norm (), 1e-12);
  // Truncated file: a clear error naming the file.
  {
    std::ifstream in (path, std::ios::binary);
    std::string all ((std::istreambuf_iterator<char> (in)), std::istreambuf_iterator<char> ());
    std::ofstream out (path + ".cut", std::ios::binary);
    out.write (all.data (), all.size () / 2);
  }
  try
  {
    SdfField::load (path + ".cut");
    FAIL () << "a truncated field loaded";
  }
  catch (const std::runtime_error &e)
  {
    EXPECT_NE (std::string (e.what ()).find (path + ".cut"), std::string::npos) << e.what ();
  }
  EXPECT_THROW (SdfField::load (path + ".missing"), std::runtime_error);
  EXPECT_THROW (SdfField::load (path, "cuda:7"), std::runtime_error);  // no such device here
  std::remove (path.c_str ());
  std::remove ((path + ".cut").c_str ());
}

TEST (Field, OnSurfaceConstraintAtBoundaryPointsPullsThemOntoTheZeroLevel)
{
  // -adl_samples boundary -adl_loss hinge: the critic judges s at the solid cloud's boundary; with a heavy
  // weight (0.1: mean |s| there −33 %) the learned s there is closer to 0 than without it. Same seed, same result.
  const auto solid = test_shapes::solidTorus (6, 2.5, 0.5, Eigen::Vector3d (1, 2, 3));
  const PointMatrix cloud = test_shapes::toMatrix (*solid);
  SdfOptions o = tinyOptions ();
  o.network.hidden_width = 64;
  o.schedule.iterations = 150;
  o.schedule.warmup_iterations = 10;
  o.losses.use_scc = false;
  o.losses.use_adl = false;
  const SdfField plain = SdfTrainer (o).train (cloud);
  o.losses.use_adl = true;
  o.losses.adversarial_samples = AdversarialSamples::Boundary;
  o.losses.adversarial_loss = AdversarialLoss::Hinge;
  o.discriminator.init = DiscriminatorInit::Default;
  o.losses.lambda_adv = 0.1;  // 0.5 and more: the game oscillates and |s| grows (measured on this cloud)
  TrainingReport rep;
  const SdfField judged = SdfTrainer (o).train (cloud, &rep);
  EXPECT_GT (rep.boundary_points, 0u);
  EXPECT_LT (rep.boundary_points, rep.training_points);
  EXPECT_TRUE (std::isfinite (rep.last.loss_adv) && std::isfinite (rep.last.loss_disc));
  // Where the constraint judges s: the outer voxels moved half a voxel outward, onto the solid's face.
  const CloudBoundary cb = boundaryPoints (cloud, 26, 1);
  PointMatrix on (cb.index.size (), 3);
  for (std::size_t i = 0; i < cb.index.size (); ++i)
    on.row (i) = cloud.row (cb.index[i]) + 0.5f * cb.spacing * cb.outward.row (i);
  const float plain_abs = plain.evaluate (on).cwiseAbs ().mean (), judged_abs = judged.evaluate (on).cwiseAbs ().mean ();
  std::printf ("mean |s| at the boundary points: %g without, %g with\n", plain_abs, judged_abs);
  EXPECT_LT (judged_abs, 0.8f * plain_abs);
  const SdfField again = SdfTrainer (o).train (cloud);
  EXPECT_EQ ((again.evaluate (on) - judged.evaluate (on)).cwiseAbs ().maxCoeff (), 0.f);
}

TEST (Field, OnSurfaceConstraintSkipsTheWallsOfSmallCavities)
{
  // A solid 14³ lattice cube with a crack 2 voxels wide and 8 × 8 inside (a lost frame inside a solid): the crack's
  // walls are the cloud's boundary too, but s = 0 there would blow an inner bubble; only the outer layer is judged.
  PointMatrix cube (14 * 14 * 14 - 2 * 8 * 8, 3);
  int r = 0, outer = 0;
  for (int i = 0; i < 14; ++i)
    for (int j = 0; j < 14; ++j)
      for (int k = 0; k < 14; ++k)
      {
        if (i >= 6 && i <= 7 && j >= 3 && j <= 10 && k >= 3 && k <= 10)
          continue;
        cube.row (r++) << 0.5f * i, 0.5f * j, 0.5f * k;
        outer += std::min ({i, j, k}) == 0 || std::max ({i, j, k}) == 13;
      }
  const CloudBoundary cb = boundaryPoints (cube, 26, 1);
  EXPECT_GT (cb.index.size (), std::size_t (outer));  // the cavity's walls are found
  SdfOptions o = tinyOptions ();
  o.schedule.iterations = 2;
  o.losses.use_adl = true;
  o.losses.adversarial_samples = AdversarialSamples::Boundary;
  o.discriminator.init = DiscriminatorInit::Default;
  TrainingReport rep;
  SdfTrainer (o).train (cube, &rep);
  EXPECT_EQ (rep.boundary_points, std::size_t (outer));
}

TEST (Field, WarmStartTakesTheSignFromTheOccupancy)
{
  // A short ring around the x axis, its canal at the box centre (the atlas phantom's case): the pull loss cannot
  // tell s from -s, so from the initial sphere the canal stays inside; fitted first to the occupancy's signed
  // distance, the canal is outside and the wall inside.
  pcl::PointCloud<pcl::PointXYZ> ring;
  for (float x = -2; x <= 2; x += 0.5f)
    for (float y = -9; y <= 9; y += 0.5f)
      for (float z = -9; z <= 9; z += 0.5f)
        if (std::hypot (y, z) >= 7 && std::hypot (y, z) <= 9)
          ring.push_back (pcl::PointXYZ (x, y, z));
  const PointMatrix cloud = test_shapes::toMatrix (ring);
  SdfOptions o = tinyOptions ();
  o.network.hidden_layers = 3;
  o.network.skip_layer = -1;
  o.network.hidden_width = 64;
  o.schedule.learning_rate = 2e-3;  // small_network's
  o.schedule.iterations = 150;
  o.schedule.warmup_iterations = 10;
  o.losses.use_adl = false;
  PointMatrix probe (3, 3);
  probe << 0, 0, 0,  // the canal's centre
      0, 8, 0,       // in the wall
      0, 0, 12;      // outside
  const Eigen::VectorXf plain = SdfTrainer (o).train (cloud).evaluate (probe);
  o.network.warm_start_steps = 300;  // 100 moved the canal's s from -3 to -0.5 only
  TrainingReport rep;
  const Eigen::VectorXf warm = SdfTrainer (o).train (cloud, &rep).evaluate (probe);
  std::printf ("canal / wall / outside: %g %g %g from the sphere, %g %g %g warm (%d steps, |error| %g)\n", plain[0],
               plain[1], plain[2], warm[0], warm[1], warm[2], rep.warm_start_steps, rep.warm_start_loss);
  EXPECT_LT (plain[0], 0);  // the failure the warm start is for
  EXPECT_GT (warm[0], 0);
  EXPECT_LT (warm[1], 0);
  EXPECT_GT (warm[2], 0);
  EXPECT_EQ (rep.warm_start_steps, 300);
  EXPECT_TRUE (rep.warm_start_skipped.empty ());
  EXPECT_GT (rep.warm_start_s, 0);
  EXPECT_EQ ((SdfTrainer (o).train (cloud).evaluate (probe) - warm).cwiseAbs ().maxCoeff (), 0.f);
  // A cloud whose grid would be too fine (a dense cluster sets the spacing, one far point the extent): the warm start
  // is skipped with the reason, and training runs as without it.
  pcl::PointCloud<pcl::PointXYZ> odd;
  for (int i = 0; i < 200; ++i)
    odd.push_back (pcl::PointXYZ (0.001f * i, 0.0005f * (i % 7), 0));
  odd.push_back (pcl::PointXYZ (50, 50, 50));
  TrainingReport skipped;
  SdfTrainer (o).train (test_shapes::toMatrix (odd), &skipped);
  EXPECT_EQ (skipped.warm_start_steps, 0);
  EXPECT_NE (skipped.warm_start_skipped.find ("more than 2^28"), std::string::npos) << skipped.warm_start_skipped;
  EXPECT_EQ (skipped.iterations_run, o.schedule.iterations);
}

TEST (Field, SccWeightInPointSpacingsIsTheSpacingTimesTheSetting)
{
  // A lattice ball of spacing 0.5: normalised, its spacing is 0.5 / the largest extent, and lambda_scc_spacing c
  // trains exactly as lambda_scc = c × that spacing; twice the ball at the same spacing gets half the weight.
  auto ball = [] (float radius) {
    pcl::PointCloud<pcl::PointXYZ> c;
    for (float x = -radius; x <= radius; x += 0.5f)
      for (float y = -radius; y <= radius; y += 0.5f)
        for (float z = -radius; z <= radius; z += 0.5f)
          if (x * x + y * y + z * z <= radius * radius)
            c.push_back (pcl::PointXYZ (x, y, z));
    return test_shapes::toMatrix (c);
  };
  SdfOptions o = tinyOptions ();
  o.schedule.iterations = 20;
  o.losses.use_adl = false;
  o.losses.lambda_scc_spacing = 0.4;
  const PointMatrix small = ball (4), large = ball (8);
  TrainingReport rs, rl;
  const Eigen::VectorXf by_spacing = SdfTrainer (o).train (small, &rs).evaluate (small.topRows (50));
  SdfTrainer (o).train (large, &rl);
  const double extent_small = (small.colwise ().maxCoeff () - small.colwise ().minCoeff ()).maxCoeff ();
  const double extent_large = (large.colwise ().maxCoeff () - large.colwise ().minCoeff ()).maxCoeff ();
  EXPECT_NEAR (rs.point_spacing, 0.5 / extent_small, 1e-6);
  EXPECT_NEAR (rs.lambda_scc, 0.4 * 0.5 / extent_small, 1e-7);
  EXPECT_NEAR (rl.lambda_scc, 0.4 * 0.5 / extent_large, 1e-7);
  EXPECT_NEAR (rs.lambda_scc / rl.lambda_scc, extent_large / extent_small, 1e-5);
  SdfOptions fixed = o;
  fixed.losses.lambda_scc_spacing = 0;
  fixed.losses.lambda_scc = rs.lambda_scc;
  TrainingReport rf;
  const Eigen::VectorXf by_value = SdfTrainer (fixed).train (small, &rf).evaluate (small.topRows (50));
  EXPECT_EQ (rf.lambda_scc, rs.lambda_scc);
  EXPECT_EQ ((by_value - by_spacing).cwiseAbs ().maxCoeff (), 0.f);
  // Off by default (every preset): the weight is lambda_scc; without SCC it is 0.
  TrainingReport rd;
  SdfTrainer (tinyOptions ()).train (small, &rd);
  EXPECT_EQ (rd.lambda_scc, tinyOptions ().losses.lambda_scc);
  fixed.losses.use_scc = false;
  SdfTrainer (fixed).train (small, &rd);
  EXPECT_EQ (rd.lambda_scc, 0.0);
  o.losses.lambda_scc_spacing = -1;
  EXPECT_THROW (o.validate (), std::invalid_argument);
}

TEST (Field, BoundaryOnlyTrainsOnTheSolidsOuterLayerAndOnAllOfASurface)
{
  // A lattice ball: only its outer layer is trained on (boundaryPoints' count, far fewer than all); a spherical shell
  // (a surface cloud) is its own boundary and is kept whole. The grid field refuses the setting.
  pcl::PointCloud<pcl::PointXYZ> ball, shell;
  for (float x = -4; x <= 4; x += 0.5f)
    for (float y = -4; y <= 4; y += 0.5f)
      for (float z = -4; z <= 4; z += 0.5f)
        if (x * x + y * y + z * z <= 16)
          ball.push_back (pcl::PointXYZ (x, y, z));
  for (int i = 0; i < 2000; ++i)
  {
    const double t = std::acos (1 - 2 * (i + 0.5) / 2000), p = i * 2.399963;  // a Fibonacci sphere
    shell.push_back (pcl::PointXYZ (float (4 * std::sin (t) * std::cos (p)), float (4 * std::sin (t) * std::sin (p)),
                                    float (4 * std::cos (t))));
  }
  SdfOptions o = tinyOptions ();
  o.losses.use_adl = false;
  o.sampling.boundary_only = true;
  const PointMatrix solid = test_shapes::toMatrix (ball), surface = test_shapes::toMatrix (shell);
  const UnitBoxNormalisation norm = UnitBoxNormalisation::fromPoints (solid);
  const std::size_t outer = boundaryPoints (norm.toNormalised (solid), 26).index.size ();
  TrainingReport rep;
  SdfTrainer (o).train (solid, &rep);
  EXPECT_EQ (rep.input_points, std::size_t (solid.rows ()));
  EXPECT_EQ (rep.training_points, outer);
  EXPECT_LT (outer, std::size_t (solid.rows ()) / 2);
  EXPECT_GT (outer, std::size_t (4 * M_PI * 16 / 0.25 / 2));  // at least half the sphere's area in lattice cells
  SdfTrainer (o).train (surface, &rep);
  EXPECT_EQ (rep.training_points, std::size_t (surface.rows ()));
  o.field = FieldType::Grid;
  EXPECT_THROW (o.validate (), std::invalid_argument);
}
