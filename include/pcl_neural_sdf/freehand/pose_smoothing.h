#pragma once

#include <pcl_neural_sdf/io/tracked_sequence.h>

#include <cstddef>
#include <string>

namespace pcl_neural_sdf
{
/** What smoothTrackedPoses changed. */
struct PoseSmoothingStats
{
  int half_window = 0;                ///< the window used (chosen by choosePoseSmoothing when asked for -1)
  std::size_t frames = 0;             ///< frames whose pose was smoothed (those with a valid pose)
  double rms_translation_mm = 0;      ///< RMS of the translation moved
  double max_translation_mm = 0;
  double rms_rotation_deg = 0;        ///< RMS of the rotation angle moved
};

/** A Savitzky–Golay filter of the valid poses `name` along the sequence: each frame's pose is replaced by the value at
  * its own time of a least-squares quadratic in time fitted over the `half_window` valid poses before and after it
  * (fewer at the ends; translation per axis, rotation as the rotation vector relative to the frame's own). A tracker's
  * jitter is independent from frame to frame while a hand's motion is smooth at the frame rate, so the jitter falls by
  * about √(9 / (8·half_window)) and a motion with constant acceleration is kept exactly. The abscissa is the frames'
  * timestamps when they increase strictly (dropped frames then leave a gap), else the frame index. Frames with a
  * missing or invalid pose are left as they are and are not neighbours, nor are two poses either side of a tracking
  * jump (trackingJumps' rule: > 200 mm at > 2000 mm/s). half_window 0: nothing changes; 1: nothing
  * either in the interior (a quadratic through 3 poses); -1: the window choosePoseSmoothing picks. */
PoseSmoothingStats smoothTrackedPoses (TrackedSequence &sequence, const std::string &name, int half_window);

/** The half window, 1 … max_half_window, whose fit predicts each valid pose best from its neighbours alone
  * (leave-one-out cross-validation of the same filter): the squared error of the translation plus that of the
  * rotation at `lever_mm` from the probe (an image's depth). The jitter a tracker adds is unpredictable from the
  * neighbours, the motion is not, so a noisy track gets a wide window and a clean one 1 (no change). A wider
  * window has to predict better by 0.1 % to be chosen. */
constexpr int kPoseSmoothingMaxHalfWindow = 10;
constexpr double kPoseSmoothingLeverMm = 50.0;
int choosePoseSmoothing (const TrackedSequence &sequence, const std::string &name,
                         int max_half_window = kPoseSmoothingMaxHalfWindow, double lever_mm = kPoseSmoothingLeverMm);
} // namespace pcl_neural_sdf
