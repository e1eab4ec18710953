#include <pcl_neural_sdf/filters/oriented_normals.h>

#include "test_shapes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>
#include <stdexcept>

using namespace pcl_neural_sdf;

namespace
{
/** Points on a torus surface (ring R, tube r, axis z), area-uniform, with Gaussian noise σ, and their true normals. */
void
torusSurface (double R, double r, std::size_t n, double sigma, PointMatrix &points, PointMatrix &normals)
{
  std::mt19937 rng (5);
  std::uniform_real_distribution<double> u (0, 2 * M_PI), accept (0, 1);
  std::normal_distribution<double> noise (0, sigma);
  points.resize (Eigen::Index (n), 3);
  normals.resize (Eigen::Index (n), 3);
  for (Eigen::Index i = 0; i < Eigen::Index (n);)
  {
    const double a = u (rng), b = u (rng);
    if (accept (rng) > (R + r * std::cos (b)) / (R + r))  // area element ∝ R + r cos b
      continue;
    const Eigen::Vector3d nrm (std::cos (b) * std::cos (a), std::cos (b) * std::sin (a), std::sin (b));
    const Eigen::Vector3d p = Eigen::Vector3d (R * std::cos (a), R * std::sin (a), 0) + r * nrm +
                              Eigen::Vector3d (noise (rng), noise (rng), noise (rng));
    points.row (i) = p.cast<float> ().transpose ();
    normals.row (i) = nrm.cast<float> ().transpose ();
    ++i;
  }
}
} // namespace

TEST (OrientedNormals, AClosedSurfacesNormalsAllPointOutEvenWhereTheyFaceTheCentroid)
{
  // A torus's inner side faces the centroid: a viewpoint rule (pcl::NormalEstimation's) turns those normals inward;
  // the spanning tree carries the outward sign round the tube.
  for (double sigma : {0.0, 0.1})
  {
    PointMatrix points, truth;
    torusSurface (10, 3, 20000, sigma, points, truth);
    const PointMatrix n = estimateOrientedNormals (points, 20, 1);
    ASSERT_EQ (n.rows (), points.rows ());
    std::size_t wrong = 0;
    double worst_unit = 0, mean_cos = 0;
    for (Eigen::Index i = 0; i < n.rows (); ++i)
    {
      worst_unit = std::max (worst_unit, std::fabs (double (n.row (i).norm ()) - 1.0));
      const double c = n.row (i).dot (truth.row (i));
      wrong += c < 0;
      mean_cos += c / double (n.rows ());
    }
    EXPECT_LT (worst_unit, 1e-5);
    EXPECT_EQ (wrong, 0u) << "noise " << sigma;
    EXPECT_GT (mean_cos, sigma > 0 ? 0.97 : 0.995) << "noise " << sigma;
    // Closed and consistent: they integrate to (about) zero, the test the grid uses to tell closed from open.
    EXPECT_LT (n.colwise ().mean ().norm (), 0.05f);
  }
}

TEST (OrientedNormals, AnOpenScansNormalsAgreeAndIntegrateToWhatIsMissing)
{
  const PointMatrix dome = test_shapes::toMatrix (*test_shapes::openHemisphere (10.0, 5000));
  const PointMatrix n = estimateOrientedNormals (dome, 20, 1);
  // One side throughout: every normal along the radius with the same sign, here outward (away from the centroid at
  // the outermost point).
  std::size_t outward = 0;
  for (Eigen::Index i = 0; i < n.rows (); ++i)
  {
    const Eigen::RowVector3f radial = dome.row (i).normalized ();
    EXPECT_GT (std::fabs (n.row (i).dot (radial)), 0.95f) << i;
    outward += n.row (i).dot (radial) > 0;
  }
  EXPECT_EQ (outward, std::size_t (n.rows ()));
  EXPECT_GT (n.colwise ().mean ().norm (), 0.4f);  // a half sphere's unit normals average 0.5 long
}

TEST (OrientedNormals, AThinPlatesFacesKeepTheirOwnNormalsWhereTheNeighboursReachTheFarFace)
{
  // A 50 × 35 × 1.5 mm plate of 10 000 points: 20 neighbours reach 1.5 mm, the far face. Their PCA normal then means
  // nothing (the spread across the plate, ±0.75 mm, is that along it); the nearest 10 lie on one face.
  std::vector<Eigen::Vector3d> truth;
  const PointMatrix plate = test_shapes::toMatrix (*test_shapes::boxSurface ({25, 17.5, 0.75}, 10000, 0.0, 11, &truth));
  const PointMatrix n = estimateOrientedNormals (plate, 20, 1);
  std::size_t face = 0, right = 0;
  for (Eigen::Index i = 0; i < n.rows (); ++i)
    if (truth[std::size_t (i)].z () != 0 && std::fabs (plate (i, 0)) < 23 && std::fabs (plate (i, 1)) < 15.5)
    {
      ++face;  // on a face, 2 mm or more from the rim
      right += n.row (i).cast<double> ().dot (truth[std::size_t (i)]) > 0.95;
    }
  ASSERT_GT (face, 7000u);
  EXPECT_GT (double (right), 0.97 * double (face)) << right << " of " << face << " face normals outward, within 18°";
}

TEST (OrientedNormals, TooFewPointsOrNeighboursAreRefused)
{
  PointMatrix few (5, 3);
  few.setRandom ();
  EXPECT_THROW (estimateOrientedNormals (few, 20), std::invalid_argument);
  EXPECT_THROW (estimateOrientedNormals (few, 2), std::invalid_argument);
  EXPECT_NO_THROW (estimateOrientedNormals (few, 5));
}
