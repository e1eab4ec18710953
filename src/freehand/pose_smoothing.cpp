#include <pcl_neural_sdf/freehand/pose_smoothing.h>
#include <pcl_neural_sdf/freehand/tracking_jumps.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace pcl_neural_sdf
{
namespace
{
Eigen::Vector3d
rotationVector (const Eigen::Matrix3d &r)
{
  const Eigen::AngleAxisd aa (r);
  return aa.angle () * aa.axis ();
}

Eigen::Matrix3d
rotationFromVector (const Eigen::Vector3d &v)
{
  const double a = v.norm ();
  return a < 1e-15 ? Eigen::Matrix3d::Identity () : Eigen::AngleAxisd (a, v / a).toRotationMatrix ();
}

/** Orthonormal rotation part of a rigid pose (the file's may carry rounding). */
Eigen::Matrix3d
rotationOf (const Eigen::Matrix4d &m)
{
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd (m.topLeftCorner<3, 3> (), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixU () * svd.matrixV ().transpose ();
  if (r.determinant () < 0)
  {
    Eigen::Matrix3d u = svd.matrixU ();
    u.col (2) *= -1;
    r = u * svd.matrixV ().transpose ();
  }
  return r;
}

/** The valid poses of one name along the sequence, with the abscissa of the fits. */
struct PoseTrack
{
  std::vector<std::size_t> frame;  ///< index into the sequence
  std::vector<double> t;
  std::vector<Eigen::Matrix3d> r;
  std::vector<Eigen::Vector3d> p;
  std::vector<int> segment;  ///< poses on either side of a tracking jump are never neighbours

  std::size_t size () const { return frame.size (); }

  /** The quadratic fit over the valid poses within h of k (k itself left out when leave_out), at k's time: position
    * and rotation vector relative to r[k]. Needs h >= 1 and a pose each side or two on one. */
  void fitAt (std::size_t k, int h, bool leave_out, Eigen::Vector3d &pos, Eigen::Vector3d &rot) const
  {
    const std::size_t n = size ();
    std::size_t a = k >= std::size_t (h) ? k - h : 0, b = std::min (n - 1, k + h);
    while (segment[a] != segment[k])
      ++a;
    while (segment[b] != segment[k])
      --b;
    if (b == a)  // alone between two jumps: kept (and, left out, predicted by nothing: no error counted)
    {
      pos = p[k];
      rot = Eigen::Vector3d::Zero ();
      return;
    }
    const int m = int (b - a + 1) - (leave_out ? 1 : 0), order = std::min (2, m - 1);
    // Abscissa centred on the frame and scaled by the window's span, so the normal equations stay well conditioned.
    const double span = std::max (std::fabs (t[b] - t[k]), std::fabs (t[k] - t[a]));
    Eigen::MatrixXd basis (m, order + 1), values (m, 6);
    int row = 0;
    for (std::size_t j = a; j <= b; ++j)
    {
      if (leave_out && j == k)
        continue;
      const double x = (t[j] - t[k]) / span;
      for (int c = 0; c <= order; ++c)
        basis (row, c) = std::pow (x, c);
      values.block<1, 3> (row, 0) = p[j].transpose ();
      values.block<1, 3> (row, 3) = rotationVector (r[k].transpose () * r[j]).transpose ();
      ++row;
    }
    // The fit's value at x = 0 is its constant coefficient.
    const Eigen::MatrixXd coef = basis.colPivHouseholderQr ().solve (values);
    pos = coef.block<1, 3> (0, 0).transpose ();
    rot = coef.block<1, 3> (0, 3).transpose ();
  }
};

PoseTrack
trackOf (const TrackedSequence &seq, const std::string &name)
{
  PoseTrack tr;
  for (std::size_t i = 0; i < seq.frames.size (); ++i)
    if (seq.frames[i].validTransform (name))
      tr.frame.push_back (i);
  bool by_time = true;
  for (std::size_t k = 1; k < tr.size () && by_time; ++k)
    by_time = seq.frames[tr.frame[k]].timestamp > seq.frames[tr.frame[k - 1]].timestamp;
  for (const std::size_t i : tr.frame)
  {
    const Eigen::Matrix4d &m = seq.frames[i].transforms.at (name);
    tr.t.push_back (by_time ? seq.frames[i].timestamp : double (i));
    tr.r.push_back (rotationOf (m));
    tr.p.push_back (m.topRightCorner<3, 1> ());
  }
  // The jumps trackingJumps warns of (a tracker that lost the marker), and pauses in the recording longer than 5
  // median frame intervals (the probe lifted between the sweeps of a multi-view sequence: a quadratic across the
  // pause bent both sweeps' ends by up to 5 mm, and the views' turn made every rotation window 1).
  const double median = by_time ? medianFrameInterval (tr.t) : 0.0;
  tr.segment.assign (tr.size (), 0);
  for (std::size_t k = 1; k < tr.size (); ++k)
  {
    const double dt = seq.frames[tr.frame[k]].timestamp - seq.frames[tr.frame[k - 1]].timestamp;
    const bool pause = isRecordingPause (tr.t[k] - tr.t[k - 1], median);
    tr.segment[k] = tr.segment[k - 1] + (pause || isTrackingJump ((tr.p[k] - tr.p[k - 1]).norm (), dt) ? 1 : 0);
  }
  return tr;
}

PoseSmoothingWindows
chooseWindows (const PoseTrack &tr, int max_half_window)
{
  const std::size_t n = tr.size ();
  PoseSmoothingWindows best{1, 1};
  if (n < 4)
    return best;
  double best_t = std::numeric_limits<double>::infinity (), best_r = best_t;
  // A wider window must predict better by a margin, so ties (a noiseless motion) keep the narrower one: 0.1 %, and
  // a micrometre² (microradian²) a pose — the rounding of exact fits is not an improvement.
  const double floor = 1e-6 * double (n);
  auto better = [floor] (double score, double best_score) {
    return score < 0.999 * best_score && best_score - score > floor;
  };
  for (int h = 1; h <= max_half_window && std::size_t (2 * h) < n; ++h)
  {
    double score_t = 0, score_r = 0;
    for (std::size_t k = 0; k < n; ++k)
    {
      Eigen::Vector3d pos, rot;
      tr.fitAt (k, h, true, pos, rot);
      score_t += (pos - tr.p[k]).squaredNorm ();
      score_r += rot.squaredNorm () * 1e6;  // mrad², so that the floor is a µrad² a pose
    }
    if (better (score_t, best_t))
    {
      best_t = score_t;
      best.translation = h;
    }
    if (better (score_r, best_r))
    {
      best_r = score_r;
      best.rotation = h;
    }
  }
  return best;
}
} // namespace

double
medianFrameInterval (const std::vector<double> &times)
{
  if (times.size () < 2)
    return 0;
  std::vector<double> steps;
  for (std::size_t k = 1; k < times.size (); ++k)
    steps.push_back (times[k] - times[k - 1]);
  std::nth_element (steps.begin (), steps.begin () + steps.size () / 2, steps.end ());
  return steps[steps.size () / 2];
}

PoseSmoothingWindows
choosePoseSmoothing (const TrackedSequence &seq, const std::string &name, int max_half_window)
{
  return chooseWindows (trackOf (seq, name), max_half_window);
}

PoseSmoothingStats
smoothTrackedPoses (TrackedSequence &seq, const std::string &name, int half_window)
{
  PoseSmoothingStats stats;
  if (half_window == 0)
    return stats;
  const PoseTrack tr = trackOf (seq, name);
  const PoseSmoothingWindows w =
      half_window < 0 ? chooseWindows (tr, kPoseSmoothingMaxHalfWindow) : PoseSmoothingWindows{half_window, half_window};
  stats.half_window = w.translation;
  stats.rotation_half_window = w.rotation;
  const std::size_t n = tr.size ();
  if (n < 3)
    return stats;
  double sum_t2 = 0, sum_a2 = 0;
  std::vector<Eigen::Matrix4d> out (n);
  for (std::size_t k = 0; k < n; ++k)
  {
    Eigen::Vector3d pos, rot, pos_of_rotation_fit;
    tr.fitAt (k, w.translation, false, pos, rot);
    if (w.rotation != w.translation)
      tr.fitAt (k, w.rotation, false, pos_of_rotation_fit, rot);
    out[k] = Eigen::Matrix4d::Identity ();
    out[k].topLeftCorner<3, 3> () = tr.r[k] * rotationFromVector (rot);
    out[k].topRightCorner<3, 1> () = pos;
    const double moved = (pos - tr.p[k]).norm ();
    sum_t2 += moved * moved;
    sum_a2 += rot.squaredNorm ();
    stats.max_translation_mm = std::max (stats.max_translation_mm, moved);
  }
  for (std::size_t k = 0; k < n; ++k)
    seq.frames[tr.frame[k]].transforms[name] = out[k];
  stats.frames = n;
  stats.rms_translation_mm = std::sqrt (sum_t2 / double (n));
  stats.rms_rotation_deg = std::sqrt (sum_a2 / double (n)) * 180.0 / M_PI;
  return stats;
}
} // namespace pcl_neural_sdf
