#include <pcl_neural_sdf/sdf/normalisation.h>

#include <stdexcept>
#include <string>

namespace pcl_neural_sdf
{
UnitBoxNormalisation
UnitBoxNormalisation::fromPoints (const PointMatrix &points)
{
  if (points.rows () == 0)
    throw std::invalid_argument ("the point cloud is empty");
  if (!points.allFinite ())
    throw std::invalid_argument ("the point cloud contains non-finite (NaN or Inf) coordinates");
  const Eigen::Vector3d lo = points.colwise ().minCoeff ().transpose ().cast<double> ();
  const Eigen::Vector3d hi = points.colwise ().maxCoeff ().transpose ().cast<double> ();
  const double extent = (hi - lo).maxCoeff ();
  if (!(extent > 0))
    throw std::invalid_argument ("the point cloud has zero extent (all points coincide)");
  UnitBoxNormalisation n;
  n.centre = 0.5 * (lo + hi);
  n.scale = extent;
  n.box_min = lo;
  n.box_max = hi;
  return n;
}

PointMatrix
UnitBoxNormalisation::toNormalised (const PointMatrix &input) const
{
  const Eigen::RowVector3f c = centre.transpose ().cast<float> ();
  PointMatrix out = (input.rowwise () - c) / static_cast<float> (scale);
  return out;
}

PointMatrix
UnitBoxNormalisation::toInput (const PointMatrix &normalised) const
{
  const Eigen::RowVector3f c = centre.transpose ().cast<float> ();
  PointMatrix out = (normalised * static_cast<float> (scale)).rowwise () + c;
  return out;
}

} // namespace pcl_neural_sdf
