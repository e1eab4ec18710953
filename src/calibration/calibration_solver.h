// Internal: the image→reference model, the Ceres solve, then parameter standard deviations and a conditioning verdict
// from ceres::Covariance, shared by the N-wire, point-target, plane and self-consistency calibrations. Includes Ceres:
// never included by public headers.
#pragma once

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
/** An image pixel through ImageToProbe (angle-axis, translation, scales sx, sy; a fixed shear k: x = sx·u + k·v) and
  * a fixed probe → reference pose. */
template <typename T>
void
imageToReference (const T *aa, const T *t, const T *s, const Eigen::Vector2d &px, const Eigen::Matrix4d &probe_to_ref,
                  T *x, double shear = 0)
{
  const T p[3] = {T (px.x ()) * s[0] + T (shear * px.y ()), T (px.y ()) * s[1], T (0)};
  T q[3];
  ceres::AngleAxisRotatePoint (aa, p, q);
  for (int k = 0; k < 3; ++k)
    q[k] += t[k];
  for (int r = 0; r < 3; ++r)
    x[r] = T (probe_to_ref (r, 0)) * q[0] + T (probe_to_ref (r, 1)) * q[1] + T (probe_to_ref (r, 2)) * q[2] +
           T (probe_to_ref (r, 3));
}

/** Solves to tight tolerances (the problems are small: milliseconds); throws naming `what` if Ceres fails. */
inline ceres::Solver::Summary
solveCalibration (ceres::Problem &problem, int max_iterations, const std::string &what)
{
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.gradient_tolerance = 1e-12;
  ceres::Solver::Summary summary;
  ceres::Solve (so, &problem, &summary);
  if (!summary.IsSolutionUsable ())
    throw std::runtime_error (what + ": Ceres failed: " + summary.message);
  return summary;
}

struct Uncertainty
{
  std::vector<double> stddev;  ///< per parameter block, its diagonal, in block order; empty when rank deficient
  bool poorly_conditioned = false;
  /** The Jacobian's rank is below the free parameters: the data cannot determine the calibration (e.g. every frame in
    * one pose), however small the residuals; an exact fit of such data reports σ = 0 and rms 0. */
  bool rank_deficient = false;
  std::string note;
};

/** The rank of the problem's Jacobian over its free (non-constant) parameter blocks, in their tangent spaces
  * (singular values above 10⁻⁹ of the largest, columns scaled to unit norm so that mm and radians do not decide it),
  * and in `columns` how many free parameters there are. */
inline int
jacobianRank (ceres::Problem &problem, int &columns)
{
  ceres::Problem::EvaluateOptions eo;
  std::vector<double *> all;
  problem.GetParameterBlocks (&all);
  for (double *b : all)
    if (!problem.IsParameterBlockConstant (b))
      eo.parameter_blocks.push_back (b);
  ceres::CRSMatrix crs;
  columns = 0;
  if (!problem.Evaluate (eo, nullptr, nullptr, nullptr, &crs))
    return 0;
  columns = crs.num_cols;
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero (crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k)
      j (r, crs.cols[k]) = crs.values[k];
  for (int c = 0; c < j.cols (); ++c)
    if (j.col (c).norm () > 0)
      j.col (c) /= j.col (c).norm ();
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd> (j).singularValues ();
  int rank = 0;
  for (Eigen::Index i = 0; i < sv.size (); ++i)
    rank += sv[0] > 0 && sv[i] > 1e-9 * sv[0];
  return rank;
}

/** `blocks`: (pointer, size) in report order; the first three are the angle-axis, then the translation (3), then
  * the scales (sx, sy[, shear]) when they are estimated. σ² = Σ residual² / (residuals − parameters) scales (JᵀJ)⁻¹. */
inline Uncertainty
calibrationUncertainty (ceres::Problem &problem, const std::vector<std::pair<double *, int>> &blocks, double sum_squares,
                        std::size_t residuals, int free_parameters, const double *scale)
{
  Uncertainty u;
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;  // report instead of failing on a rank-deficient problem
  co.min_reciprocal_condition_number = 1e-12;
  ceres::Covariance cov (co);
  std::vector<std::pair<const double *, const double *>> pairs;
  for (const auto &b : blocks)
    pairs.push_back ({b.first, b.first});
  const double sigma2 = sum_squares / std::max (1.0, double (residuals) - free_parameters);
  std::ostringstream note;
  int columns = 0;
  const int rank = jacobianRank (problem, columns);
  if (rank < columns)
  {
    u.poorly_conditioned = u.rank_deficient = true;
    note << "the poses determine only " << rank << " of the " << columns
         << " parameters (e.g. every frame in one pose, or no rotation): rotate and move the probe between frames";
    u.note = note.str ();
    return u;
  }
  if (!cov.Compute (pairs, &problem))
  {
    u.poorly_conditioned = true;
    u.note = "the covariance is rank deficient: the poses do not determine every parameter (e.g. no rotation)";
    return u;
  }
  for (const auto &b : blocks)
  {
    std::vector<double> c (b.second * b.second);
    cov.GetCovarianceBlock (b.first, b.first, c.data ());
    for (int k = 0; k < b.second; ++k)
      u.stddev.push_back (std::sqrt (std::max (0.0, c[k * (b.second + 1)] * sigma2)));
  }
  const double rot_deg = 180.0 / M_PI * std::max ({u.stddev[0], u.stddev[1], u.stddev[2]});
  const double trans_mm = std::max ({u.stddev[3], u.stddev[4], u.stddev[5]});
  const double scale_rel = u.stddev.size () >= 8 ? std::max (u.stddev[6] / scale[0], u.stddev[7] / scale[1]) : 0.0;
  if (!(rot_deg < 0.5 && trans_mm < 0.5 && scale_rel < 0.01))
  {
    u.poorly_conditioned = true;
    note << "parameter standard deviations reach " << rot_deg << " deg, " << trans_mm << " mm, " << 100 * scale_rel
         << " % of the scale (limits 0.5 deg, 0.5 mm, 1 %): vary the probe's orientation and position more";
    u.note = note.str ();
  }
  return u;
}
} // namespace detail
} // namespace pcl_neural_sdf
