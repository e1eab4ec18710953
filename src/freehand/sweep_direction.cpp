#include <pcl_neural_sdf/freehand/sweep_direction.h>

#include <Eigen/Eigenvalues>

namespace pcl_neural_sdf
{
SweepDirection
sweepDirection (const TrackedSequence &seq, const MaskToPointCloud &mapper, double min_coherence)
{
  SweepDirection out;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero ();
  for (std::size_t i = 0; i < seq.frames.size (); i += std::size_t (mapper.getFrameInterval ()))
  {
    Eigen::Matrix4d m;
    if (!mapper.frameMatrix (seq.frames[i], m))
      continue;
    // The image plane's normal: the pixel axes' cross product (ImageToProbe's columns are scaled by the pixel size).
    const Eigen::Vector3d n = m.block<3, 1> (0, 0).cross (m.block<3, 1> (0, 1));
    if (!(n.norm () > 0))
      continue;
    const Eigen::Vector3d u = n.normalized ();
    scatter += u * u.transpose ();
    ++out.frames;
  }
  if (out.frames < 2)
    return out;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig (scatter / double (out.frames));
  out.coherence = eig.eigenvalues () (2);
  if (out.coherence >= min_coherence)
    out.direction = eig.eigenvectors ().col (2).normalized ();
  return out;
}
} // namespace pcl_neural_sdf
