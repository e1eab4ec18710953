#pragma once

#include <pcl_neural_sdf/io/tracked_sequence.h>

#include <string>

namespace pcl_neural_sdf
{
/** Tracking that a hand cannot do: the valid poses `name` of consecutive frames more than `max_jump_mm` apart at more
  * than `max_speed_mm_s` (timestamps; without them, the jump alone). Empty when there is none; else one line naming
  * the first frame pairs, the count and the likely cause, for the tools to print as a warning. (Translations beyond
  * any tracker's range, 100 m, are an error of validate ().) */
/** The rule of trackingJumps for two consecutive valid poses `jump_mm` apart and `dt_s` apart in time (dt <= 0: no
  * timestamps, the jump alone decides). */
inline bool
isTrackingJump (double jump_mm, double dt_s, double max_jump_mm = 200, double max_speed_mm_s = 2000)
{
  return jump_mm > max_jump_mm && (!(dt_s > 0) || jump_mm / dt_s > max_speed_mm_s);
}

std::string trackingJumps (const TrackedSequence &sequence, const std::string &name = "ProbeToTracker",
                           double max_jump_mm = 200, double max_speed_mm_s = 2000);
} // namespace pcl_neural_sdf
