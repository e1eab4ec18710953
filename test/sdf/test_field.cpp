// The learned field: gradients and the .nsdf file.
#include "test_shapes.h"
#include "test_support.h"

#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/sdf/neural_sdf_trainer.h>
#include <pcl_neural_sdf/sdf/query_sampling.h>
#include <pcl_neural_sdf/surface/neural_implicit_surface.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <set>

using namespace pcl_neural_sdf;
using namespace test_support;

TEST (Field, GradientMatchesFiniteDifferences)
{
  NeuralSdfOptions o = tinyOptions ();
  o.hidden_layers = 3;
  o.skip_layer = 2;
  o.iterations = 30;
  const PointMatrix cloud = test_shapes::randomPoints (400, 9, 10.f, 30.f);  // input frame, scale 20
  const NeuralSdfField f = NeuralSdfTrainer (o).train (cloud);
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
static NeuralSdfField
expectSavedFieldLoadsTheSame (const NeuralSdfField &f, const std::string &path, float lo, float hi)
{
  f.save (path);
  const NeuralSdfField g = NeuralSdfField::load (path);
  const PointMatrix x = test_shapes::randomPoints (200, 4, lo, hi);
  EXPECT_LT ((f.evaluate (x) - g.evaluate (x)).cwiseAbs ().maxCoeff (), 1e-6f);
  EXPECT_EQ (f.architecture (), g.architecture ());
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
  NeuralSdfOptions o = NeuralSdfOptions::preset ("grid");
  o.iterations = 100;
  const NeuralSdfField f = NeuralSdfTrainer (o).train (test_shapes::toMatrix (ball));
  EXPECT_EQ (f.architecture ().at ("type"), "grid");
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
    NeuralSdfField::load (path + ".big");
    FAIL () << "an oversized grid header loaded";
  }
  catch (const std::runtime_error &e)
  {
    EXPECT_NE (std::string (e.what ()).find ("grid.nsdf.big"), std::string::npos) << e.what ();
  }
  // Continuing a grid field, and a grid of more than 2^27 nodes (two points 1 m apart at 0.01 mm): clear errors.
  EXPECT_THROW (NeuralSdfTrainer (o).train (test_shapes::toMatrix (ball), f, nullptr), std::invalid_argument);
  PointMatrix far (60, 3);
  for (int i = 0; i < 60; ++i)
    far.row (i) << float (i % 30) * 0.01f + (i < 30 ? 0.f : 1000.f), 0.f, 0.f;
  o.knn_k = 5;
  EXPECT_THROW (NeuralSdfTrainer (o).train (far), std::invalid_argument);
  std::remove (path.c_str ());
  std::remove ((path + ".big").c_str ());
}

TEST (Field, SaveLoadRoundTripAndCorruptFiles)
{
  const PointMatrix cloud = test_shapes::randomPoints (300, 2, -5.f, 5.f);
  const NeuralSdfField f = NeuralSdfTrainer (tinyOptions ()).train (cloud);
  const std::string path = tempPath ("field.nsdf");
  const NeuralSdfField g = expectSavedFieldLoadsTheSame (f, path, -6.f, 6.f);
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
    NeuralSdfField::load (path + ".cut");
    FAIL () << "a truncated field loaded";
  }
  catch (const std::runtime_error &e)
  {
    EXPECT_NE (std::string (e.what ()).find (path + ".cut"), std::string::npos) << e.what ();
  }
  EXPECT_THROW (NeuralSdfField::load (path + ".missing"), std::runtime_error);
  EXPECT_THROW (NeuralSdfField::load (path, "cuda:7"), std::runtime_error);  // no such device here
  std::remove (path.c_str ());
  std::remove ((path + ".cut").c_str ());
}
