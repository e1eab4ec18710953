#include <pcl_neural_sdf/freehand/mask_sequence.h>
#include <pcl_neural_sdf/freehand/tracking_jumps.h>
#include <pcl_neural_sdf/io/plus_config.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace pcl_neural_sdf
{
void
MaskSequenceOptions::validate () const
{
  if (frame_interval < 1)
    throw std::invalid_argument ("frame interval must be >= 1, not " + std::to_string (frame_interval));
  if (!clip.empty () && clip.size () != 4)
    throw std::invalid_argument ("clip needs x0,y0,w,h (4 numbers), not " + std::to_string (clip.size ()));
  if (!clip.empty () && (clip[0] < 0 || clip[1] < 0 || clip[2] <= 0 || clip[3] <= 0))
    throw std::invalid_argument ("clip needs x0, y0 >= 0 and w, h > 0 (pixels), not " + std::to_string (clip[0]) + "," +
                                 std::to_string (clip[1]) + "," + std::to_string (clip[2]) + "," + std::to_string (clip[3]));
  for (const double v : fan)
    if (!std::isfinite (v))
      throw std::invalid_argument ("fan values must be finite numbers");
  if (fan.size () == 6 && (fan[2] < 0 || fan[4] < -180 || fan[5] > 180))
    throw std::invalid_argument ("fan needs rmin >= 0 and angles within -180..180 degrees");
  if (pose_smoothing < -1)
    throw std::invalid_argument ("pose smoothing must be >= 0 frames (or -1: chosen per sequence), not " +
                                 std::to_string (pose_smoothing));
  if (threshold < 0 || threshold > 255)
    throw std::invalid_argument ("threshold must be 1-255 (0 = off), not " + std::to_string (threshold));
  if (threshold > 0 && !labels.empty ())
    throw std::invalid_argument ("threshold and labels select the object each on their own: give one");
  if (!fan.empty () && (fan.size () != 6 || !(fan[3] > fan[2]) || !(fan[5] > fan[4])))
    throw std::invalid_argument ("fan needs ax,ay,rmin,rmax,amin,amax with rmax > rmin and amax > amin");
}

void
checkPlausibleCalibration (const Eigen::Matrix4d &i2p, int width, int height, const std::string &source)
{
  const double sx = i2p.block<3, 1> (0, 0).norm (), sy = i2p.block<3, 1> (0, 1).norm ();
  char buf[300];
  if (!(sx >= kMinPixelMm && sx <= kMaxPixelMm && sy >= kMinPixelMm && sy <= kMaxPixelMm))
  {
    std::snprintf (buf, sizeof buf,
                   ": ImageToProbe gives pixels of %.4g x %.4g mm, outside %g-%g mm: is it written the other way round "
                   "(From=\"Probe\" To=\"Image\"), or in other units?",
                   sx, sy, kMinPixelMm, kMaxPixelMm);
    throw std::runtime_error (source + buf);
  }
  double farthest = 0;
  for (const double x : {0.0, double (width)})
    for (const double y : {0.0, double (height)})
      farthest = std::max (farthest, (i2p * Eigen::Vector4d (x, y, 0, 1)).head<3> ().norm ());
  if (farthest > kMaxImageReachMm)
  {
    std::snprintf (buf, sizeof buf,
                   ": ImageToProbe puts the %d x %d image's corners up to %.4g mm from the probe (more than %g): "
                   "a wrong translation, or units other than mm?",
                   width, height, farthest, kMaxImageReachMm);
    throw std::runtime_error (source + buf);
  }
}

MaskSequence
makeMaskSequence (TrackedSequence sequence, const std::string &source, const MaskSequenceOptions &options)
{
  options.validate ();
  MaskSequence ms;
  ms.sequence = std::move (sequence);
  ms.source = source;
  TrackedSequence &seq = ms.sequence;
  if (options.labels.empty () && options.threshold == 0)
  {
    const int levels = countGreyLevels (seq);
    if (levels > kMaxMaskGreyLevels)
      throw std::runtime_error (
          source + ": the frames hold " + std::to_string (levels) + " grey levels (a mask has 2, a label map a few): " +
          "an intensity (B-mode) image, not a segmentation; segment it first (e.g. 3D Slicer's Segment Editor), or " +
          "say which pixels are the object: -threshold T (pixels >= T) or -labels a,b");
  }
  // The poses Eq. 1 uses: ProbeToTracker, and ReferenceToTracker for the reference frame.
  std::vector<std::string> poses{"ProbeToTracker"};
  if (options.frame == MaskToPointCloud::Frame::Reference)
    poses.push_back ("ReferenceToTracker");
  for (const auto &pose : poses)
  {
    const std::string jumps = trackingJumps (seq, pose);
    if (!jumps.empty ())
      ms.warnings.push_back (source + ": " + jumps);
  }
  // After the jump check, which must see the poses as tracked.
  if (options.pose_smoothing != 0)
    for (const auto &pose : poses)
      ms.pose_smoothing.emplace_back (pose, smoothTrackedPoses (seq, pose, options.pose_smoothing));
  Eigen::Matrix4d i2p;
  if (!options.config_file.empty ())
    i2p = readConfigTransform (options.config_file, "Image", "Probe");
  else
  {
    const Eigen::Matrix4d *t = seq.frames.empty () ? nullptr : seq.frames[0].validTransform ("ImageToProbe");
    if (!t)
      throw std::runtime_error (source + ": no ImageToProbe in the sequence; give the calibration (a PLUS config, -config)");
    i2p = *t;
  }
  ms.calibration_source = options.config_file.empty () ? source : options.config_file;
  if (!isRigid (i2p, true))
    throw std::runtime_error (ms.calibration_source + ": ImageToProbe is degenerate (not rotation × pixel scales)");
  checkPlausibleCalibration (i2p, seq.width, seq.height, ms.calibration_source);
  MaskToPointCloud &m2p = ms.mapper;
  m2p.setImageToProbe (i2p);
  m2p.setCoordinateFrame (options.frame);
  m2p.setFrameInterval (options.frame_interval);
  if (!options.clip.empty ())
    m2p.setClipRectangle (options.clip[0], options.clip[1], options.clip[2], options.clip[3]);
  if (!options.fan.empty ())
    m2p.setFanMask (options.fan[0], options.fan[1], options.fan[2], options.fan[3], options.fan[4], options.fan[5]);
  m2p.setLabels (options.labels);
  m2p.setThreshold (options.threshold);
  return ms;
}

std::string
describeMaskSequence (const MaskSequence &ms)
{
  std::string s = std::to_string (ms.sequence.frames.size ()) + " frames " + std::to_string (ms.sequence.width) + "x" +
                  std::to_string (ms.sequence.height);
  for (const auto &[pose, st] : ms.pose_smoothing)
  {
    char buf[200];
    std::snprintf (buf, sizeof buf,
                   ", %s smoothed on %zu frames, %d (rotation %d) each side (moved %.2f mm RMS, %.2f max, %.2f deg RMS)",
                   pose.c_str (), st.frames, st.half_window, st.rotation_half_window, st.rms_translation_mm,
                   st.max_translation_mm, st.rms_rotation_deg);
    s += buf;
  }
  return s;
}

MaskSequence
loadMaskSequence (const std::string &path, const MaskSequenceOptions &options)
{
  options.validate ();
  return makeMaskSequence (readTrackedSequence (path), path, options);
}
} // namespace pcl_neural_sdf
