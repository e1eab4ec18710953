#include "mesh/distance_transform.h"

#include "mesh/large_buffer.h"

#include <algorithm>

namespace pcl_neural_sdf
{
namespace detail
{
namespace
{
/** One line of the 1-D transform: d[q] = min_p (q − p)² + f[p] (lower envelope of parabolas). The boundaries between
  * the envelope's parabolas are kept as fractions zn / zd (zd > 0; ±∞ as ±1 / 0) and compared by cross-multiplying,
  * not divided: the squared distances are integers, so numerators and denominators are exact in a double and every
  * comparison is the one the divisions made (their rounding, 10⁻⁹ at most, is below the 1 / (4n²) that separates two
  * different such fractions), without a division's latency on each parabola. */
void
distanceTransform1d (const double *f, int n, double *d, std::vector<int> &v, std::vector<double> &zn, std::vector<double> &zd)
{
  v.resize (n);
  zn.resize (n + 1);
  zd.resize (n + 1);
  int k = 0;
  v[0] = 0;
  zn[0] = -1;
  zd[0] = 0;
  zn[1] = 1;
  zd[1] = 0;
  for (int q = 1; q < n; ++q)
  {
    const double fq = f[q] + double (q) * q;
    double num, den;
    for (;;)  // z[0] = −∞ ends it
    {
      const int p = v[k];
      num = fq - (f[p] + double (p) * p);
      den = 2.0 * (q - p);
      if (!(num * zd[k] <= zn[k] * den))
        break;
      --k;
    }
    ++k;
    v[k] = q;
    zn[k] = num;
    zd[k] = den;
    zn[k + 1] = 1;
    zd[k + 1] = 0;
  }
  k = 0;
  for (int q = 0; q < n; ++q)
  {
    while (zn[k + 1] < q * zd[k + 1])
      ++k;
    d[q] = double (q - v[k]) * (q - v[k]) + f[v[k]];
  }
}

} // namespace

std::vector<float>
squaredDistanceTransform (const std::vector<unsigned char> &feature, const std::array<int, 3> &dims, int threads,
                          bool complement)
{
  // Squared distances in cells² are integers, exact in a float below 2^24 (4000 cells across): the volume is held in
  // floats (half the memory and traffic of doubles on a 10⁷-node lattice), each line in doubles.
  const std::size_t n = std::size_t (dims[0]) * dims[1] * dims[2];
  const float far_f = 1e20f;
  const double far = far_f;
  std::vector<float> f = largeVector<float> (n);
#pragma omp parallel for schedule(static) num_threads(threads > 0 ? threads : omp_get_num_procs ())
  for (std::ptrdiff_t i = 0; i < std::ptrdiff_t (n); ++i)
    f[std::size_t (i)] = (feature[std::size_t (i)] != 0) != complement ? 0.f : far_f;
  struct Lines
  {
    std::vector<double> line, out, zn, zd;
    std::vector<int> v;
  };
  // The x lines of a binary grid: the squared distance to the nearest feature of the line, by a scan each way (the
  // lower envelope of parabolas of height 0 or far gives exactly these integers, or far on a line without one).
  forEachLineParallel<Lines> (dims, 0, threads, [&] (Lines &, std::size_t start, std::size_t) {
    const int len = dims[0];
    float *line = f.data () + start;
    int last = -1;
    for (int i = 0; i < len; ++i)
      if (line[i] == 0.f)
        last = i;
      else if (last >= 0)
        line[i] = float (double (i - last) * (i - last));
    last = -1;
    for (int i = len - 1; i >= 0; --i)
      if (line[i] == 0.f)
        last = i;
      else if (last >= 0)
        line[i] = std::min (line[i], float (double (last - i) * (last - i)));
  });
  for (int a = 1; a < 3; ++a)
  {
    const int len = dims[a];
    forEachLineParallel<Lines> (dims, a, threads, [&] (Lines &s, std::size_t start, std::size_t stride) {
      s.line.resize (len);
      s.out.resize (len);
      bool any = false;
      for (int i = 0; i < len; ++i)
        any |= (s.line[i] = f[start + i * stride]) < far;
      if (!any)  // nothing within reach of this line: it stays far
        return;
      distanceTransform1d (s.line.data (), len, s.out.data (), s.v, s.zn, s.zd);
      for (int i = 0; i < len; ++i)
        f[start + i * stride] = float (std::min (s.out[i], far));
    });
  }
  return f;
}

} // namespace detail
} // namespace pcl_neural_sdf
