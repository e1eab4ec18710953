#include <pcl_neural_sdf/freehand/tracking_jumps.h>

#include <iomanip>
#include <sstream>

namespace pcl_neural_sdf
{
std::string
trackingJumps (const TrackedSequence &seq, const std::string &name, double max_jump_mm, double max_speed_mm_s)
{
  std::ostringstream pairs;
  std::size_t count = 0, previous = 0;
  const Eigen::Matrix4d *last = nullptr;
  for (std::size_t i = 0; i < seq.frames.size (); ++i)
  {
    const Eigen::Matrix4d *t = seq.frames[i].validTransform (name);
    if (!t)
      continue;
    if (last)
    {
      const double jump = (t->topRightCorner<3, 1> () - last->topRightCorner<3, 1> ()).norm ();
      const double dt = seq.frames[i].timestamp - seq.frames[previous].timestamp;
      if (isTrackingJump (jump, dt, max_jump_mm, max_speed_mm_s))
      {
        if (++count <= 5)
          pairs << (count > 1 ? ", " : "") << previous << "-" << i << " (" << std::fixed << std::setprecision (0) << jump << " mm)";
      }
    }
    last = t;
    previous = i;
  }
  if (!count)
    return "";
  std::ostringstream s;
  s << name << " jumps by more than " << max_jump_mm << " mm between consecutive frames " << count << " time(s): frames "
    << pairs.str () << (count > 5 ? ", ..." : "") << "; tracking glitches (a lost or swapped marker): check the tracker "
    << "or leave those frames out";
  return s.str ();
}
} // namespace pcl_neural_sdf
