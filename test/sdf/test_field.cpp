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

TEST (Field, SaveLoadRoundTripAndCorruptFiles)
{
  const PointMatrix cloud = test_shapes::randomPoints (300, 2, -5.f, 5.f);
  const NeuralSdfField f = NeuralSdfTrainer (tinyOptions ()).train (cloud);
  const std::string path = tempPath ("field.nsdf");
  f.save (path);
  const NeuralSdfField g = NeuralSdfField::load (path);
  const PointMatrix x = test_shapes::randomPoints (100, 3, -6.f, 6.f);
  EXPECT_LT ((f.evaluate (x) - g.evaluate (x)).cwiseAbs ().maxCoeff (), 1e-6f);
  EXPECT_EQ (f.architecture (), g.architecture ());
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
