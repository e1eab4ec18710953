#pragma once

#include <pcl_neural_sdf/io/tracked_sequence.h>

#include <cstddef>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** What smoothTrackedPoses changed. */
struct PoseSmoothingStats
{
  int half_window = 0;                ///< the translation's window (chosen by choosePoseSmoothing when asked for -1)
  int rotation_half_window = 0;       ///< the rotation's (the same unless chosen)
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
  * jump (trackingJumps' rule: > 200 mm at > 2000 mm/s) or of a pause longer than 5 median frame intervals (the sweeps
  * of a multi-view sequence: the probe lifted and turned in between). half_window 0: nothing changes; 1: nothing
  * either in the interior (a quadratic through 3 poses); -1: the windows choosePoseSmoothing picks, one for the
  * translation and one for the rotation. */
PoseSmoothingStats smoothTrackedPoses (TrackedSequence &sequence, const std::string &name, int half_window);

/** The median of the steps between consecutive `times` (0 for fewer than two). */
double medianFrameInterval (const std::vector<double> &times);
/** A pause in the recording: a step longer than 5 median frame intervals (the probe lifted and turned between the
  * sweeps of a multi-view sequence). The pose smoothing does not fit across one; the pose refinement does not tie the
  * frames either side. */
inline bool
isRecordingPause (double step, double median_interval)
{
  return median_interval > 0 && step > 5 * median_interval;
}

/** Half windows of the translation and the rotation. */
struct PoseSmoothingWindows
{
  int translation = 0;
  int rotation = 0;
};

/** For the translation and for the rotation separately, the half window, 1 … max_half_window, whose fit predicts each
  * valid pose best from its neighbours alone (leave-one-out cross-validation of the same filter; squared error of the
  * position, of the rotation angle). The jitter a tracker adds is unpredictable from the neighbours, the motion is
  * not, so a noisy track gets a wide window and a clean one 1 (no change). Apart because the two jitters are
  * independent: an EM tracker's 0.5° on a 0.3 mm position jitter wants a wide window for the rotation and would
  * flatten the hand's tremor if the position took it too (docs/changelog.md, "Pose smoothing's window"). A wider
  * window has to predict better by 0.1 % (and by 1 µm², 1 µrad² a pose: the rounding of exact fits is no gain). The
  * cap, 30 frames each side, is not reached on the test sweeps. */
constexpr int kPoseSmoothingMaxHalfWindow = 30;
PoseSmoothingWindows choosePoseSmoothing (const TrackedSequence &sequence, const std::string &name,
                                          int max_half_window = kPoseSmoothingMaxHalfWindow);
} // namespace pcl_neural_sdf
