#pragma once

#include <pcl_neural_sdf/io/tracked_sequence.h>
#include <pcl_neural_sdf/simulation/phantom.h>

#include <cstdint>
#include <memory>

namespace pcl_neural_sdf
{
/** Ultrasound-like corruption of the simulated masks and tracking; every parameter is seeded and documented.
  * Presets: "none", "mild", "default" (the simulator's default corruption). */
struct SweepCorruption
{
  double boundary_jitter_mm = 0.3;   ///< amplitude of a smooth random offset of the mask boundary
  double boundary_jitter_scale_mm = 4.0;  ///< spatial wavelength of that offset
  double dropout_holes_per_frame = 0.3;   ///< mean number of holes (discs cleared inside the mask) per frame
  double dropout_radius_mm = 1.5;
  double speckle_per_frame = 1.0;    ///< mean number of false-positive blobs outside the object per frame
  double speckle_radius_mm = 0.6;
  double shadow_depth_mm = 0.0;      ///< > 0: in each image column, mask pixels deeper than this below the first one are lost
  double dropped_frame_probability = 0.02;  ///< frames missing from the sequence
  double tracking_noise_mm = 1.0;    ///< EM-like per-frame position noise (standard deviation per axis)
  double tracking_noise_deg = 0.5;   ///< per-frame rotation noise (standard deviation of the angle)
  double tracking_latency_s = 0.0;   ///< a frame's reported pose is the probe's pose this long before the image
  /** An electromagnetic tracker's field distortion beside the per-frame noise: a smooth error of the reported pose
    * that depends on where the probe is (a band-limited field of the probe's position, static in the tracker frame,
    * so every view of a multi-view sweep meets the same field): position (standard deviation per axis, mm)… */
  double tracking_drift_mm = 0.0;
  double tracking_drift_deg = 0.0;           ///< …and rotation (standard deviation per axis, degrees)…
  double tracking_drift_scale_mm = 60.0;     ///< …varying over this wavelength
  std::uint64_t tracking_drift_seed = 0;     ///< the field's seed; 0: the sweep's (simulateSweeps gives all views the first's)
  double calibration_error_mm = 0.0; ///< error of the reported ImageToProbe: translation…
  double calibration_error_deg = 0.0;  ///< …and rotation (fixed for the whole sweep)

  static SweepCorruption preset (const std::string &name);
};

/** A linear probe swept along a phantom: each frame's mask is the phantom cut by its image plane. Probe frame:
  * x lateral, y elevation (the sweep direction), z depth; image columns run along x, rows along z. The true
  * ImageToProbe is [sx·x − W·sx/2, 0, sy·y]; the probe looks down the world −z axis from above the phantom. */
struct SweepSettings
{
  int image_width = 0, image_height = 0;  ///< pixels; 0 = fit the phantom (plus margins)
  double pixel_spacing_mm = 0.2;
  double frame_spacing_mm = 0.5;          ///< probe travel between frames
  double standoff_mm = 5.0;               ///< probe face above the phantom's top
  double tremor_mm = 0.5;                 ///< hand tremor: lateral and vertical wander of the path
  double tilt_deg = 3.0;                  ///< slow tilt about the probe's x and z axes along the sweep
  double frame_rate_hz = 20.0;
  /** Masks are cut in blocks of this many pixels a side, split in four until decided: a block far enough from the
    * phantom's surface (beyond its radius, the jitter's bound and twice the SDF's tolerance there,
    * Phantom::sdfWithTolerance) is decided by the SDF at its centre, single pixels one by one; the masks are the same
    * as with 1 (every pixel evaluated), which is only slower. */
  int mask_block = 64;
  /** The view: the whole sweep (path and probe) turned about the vertical axis through the phantom's centre by the
    * azimuth (0: along the tracker's x), then rolled about the sweep direction, so the probe looks down at `roll_deg`
    * from vertical. Sweeps from several views make the calibration observable from the scan (self-consistency). */
  double azimuth_deg = 0.0, roll_deg = 0.0;
  Eigen::Vector3d phantom_offset_mm{40.0, -25.0, 60.0};  ///< where the phantom sits in the tracker frame
  std::uint64_t seed = 1;
  SweepCorruption corruption;
};

struct SimulatedSweep
{
  TrackedSequence sequence;            ///< reported (noisy) poses, masks with corruption
  Eigen::Matrix4d image_to_probe_true; ///< the calibration used to cut the masks
  Eigen::Matrix4d image_to_probe_reported;  ///< what the config holds (true × calibration error)
  /** Per frame of `sequence`; each frame also carries it as its "TrueProbeToTracker" transform (written with the
    * sequence, Seq_FrameNNNN_TrueProbeToTrackerTransform), so the poses' error can be measured from the files. */
  std::vector<Eigen::Matrix4d> probe_to_tracker_true;
  pcl::PolygonMesh ground_truth;       ///< the phantom's surface in the tracker frame
  std::size_t dropped_frames = 0;
};

/** Throws std::invalid_argument on settings out of range. Deterministic for a given seed. */
SimulatedSweep simulateSweep (const Phantom &phantom, const SweepSettings &settings);

/** Several sweeps of one probe (one calibration) over the same phantom, e.g. from different views, as one sequence:
  * frames in order, timestamps continuing, one image size (the largest any view needs, unless set). The reported
  * calibration error is the first sweep's. Throws std::invalid_argument on no sweeps or settings out of range. */
SimulatedSweep simulateSweeps (const Phantom &phantom, const std::vector<SweepSettings> &sweeps);

} // namespace pcl_neural_sdf
