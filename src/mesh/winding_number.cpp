#include <pcl_neural_sdf/mesh/winding_number.h>

#include <cmath>

namespace pcl_neural_sdf
{
double
windingNumber (const TriangleMesh &mesh, const Eigen::Vector3d &p)
{
  double sum = 0;
  // One atan2 per triangle: a phantom's self-test of 2400 points on a 10⁶-triangle mesh is 2.4·10⁹ of them.
  const std::ptrdiff_t n = std::ptrdiff_t (mesh.faces.size ());
#pragma omp parallel for reduction(+ : sum) schedule(static) if (n > 20000)
  for (std::ptrdiff_t t = 0; t < n; ++t)
  {
    const auto &f = mesh.faces[std::size_t (t)];
    const Eigen::Vector3d a = mesh.vertex (f[0]) - p, b = mesh.vertex (f[1]) - p, c = mesh.vertex (f[2]) - p;
    const double la = a.norm (), lb = b.norm (), lc = c.norm ();
    const double num = a.dot (b.cross (c));
    const double den = la * lb * lc + a.dot (b) * lc + b.dot (c) * la + c.dot (a) * lb;
    sum += 2.0 * std::atan2 (num, den);
  }
  return sum / (4.0 * M_PI);
}
} // namespace pcl_neural_sdf
