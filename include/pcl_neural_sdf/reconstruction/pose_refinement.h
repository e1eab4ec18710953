/*
 * pcl_neural_sdf — neural implicit surface reconstruction for freehand 3D ultrasound.
 * BSD-3-Clause.
 */
#pragma once

#include <pcl_neural_sdf/freehand/mask_sequence.h>
#include <pcl_neural_sdf/io/json_writer.h>

#include <pcl/PolygonMesh.h>

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** The settings of refineSweepPoses. The corrections' prior is the tracker's error left after the pose smoothing; the
  * data's scale is the mask boundary's noise. */
struct PoseRefinementOptions
{
  double voxel_mm = 0.5;           ///< grid of the rounds' surfaces (the majority vote's ISO-surface)
  /** Their morphological closing, voxels; -1: 0 for views from several directions (their vote has no holes to
    * close, and the closing rounds the surface the frames are fitted to — measured on the vertebra's three views:
    * CD-L1 0.283 with 1, 0.245 with 0; with drift 0.308, 0.276; and it is a third of a round's time), 1 for a single
    * sweep (its vote has holes between the frames: with 0 its refined CD-L1 was 0.53 mm against 0.36 with 1). */
  int hole_radius = -1;
  double sigma = 1.0;              ///< their Gaussian smoothing, voxels
  /** Mask-boundary points in the fit: a seeded random subset of all of them (measured: 15 000 as good as 30 000 on
    * three-view sweeps, CD-L1 within ±3 %, and 30 % faster). */
  std::size_t max_points = 15000;
  double max_distance_mm = 2.0;    ///< boundary points farther than this from the round's surface are left out
  double boundary_sigma_mm = 0.5;  ///< the boundary points' noise (segmentation, voxels): the data term's scale
  double robust_scale_mm = 0.5;    ///< Huber loss scale on the point-to-plane residual
  /** Prior: the standard deviation of a frame's position correction, per axis, mm. -1: the tracker's own jitter, as
    * the pose smoothing measured it (the RMS it moved the positions, / √3 per axis, within 0.05–3 mm; 1 mm where
    * the poses were not smoothed): a clean tracker (an optical one, a perfect simulation) is trusted, a noisy one
    * corrected. Measured: with a fixed 1 mm / 0.5° a perfectly tracked three-view carotid got 8 % worse. */
  double position_sigma_mm = -1;
  double rotation_sigma_deg = -1;  ///< the same for the rotation, per axis (-1: the smoothing's, within 0.02–1.5°; 0.5)
  /** Prior: how much the correction may change from one frame to the next (the error left after smoothing is slow);
    * per axis, mm and degrees; -1: a fifth of the position's and rotation's prior. */
  double step_sigma_mm = -1, step_sigma_deg = -1;
  int rounds = 10;                 ///< surface → fit rounds at most
  int icp_iterations = 2;          ///< closest points ↔ solves per round
  double tolerance_mm = 0.02;      ///< a round whose RMS corner change is below this ends the refinement
  int max_solver_iterations = 10; ///< Gauss–Newton steps per closest-point set
  /** A round counts only if the consistency J falls by this fraction at least. */
  double min_improvement = 0.002;
  /** The whole refinement is kept only if J fell by this fraction overall (else the poses are returned unchanged, with
    * a note): the frames also move onto the rounds' surface where it is biased (smoothing, voxels), which lowers J a
    * little on a perfectly tracked sweep (3–4 % measured, a few per cent worse CD-L1) and much on a noisy one. */
  double min_total_improvement = 0.05;
  /** The sweep must constrain every rigid motion of all frames together this well (smallest over largest
    * eigenvalue of the point-to-plane information, rotations scaled by the sweep's size); below it (a plane, a
    * cylinder along the sweep) the poses are left unchanged, with a note. Measured: a half-space 0.013 (its only
    * features the vote region's ends), the carotid (a tube along the sweep, with its bifurcation) 0.034–0.040, the
    * vertebra 0.21. */
  double min_observability = 0.02;
  /** The same bound on the third smallest eigenvalue: a surface that leaves three rigid motions nearly unseen (a ball:
    * every turn about its centre) is left unchanged, with a note. Measured on three views: the sphere 0.037, 0.039,
    * 0.046 (refined: CD-L1 +23 %), the plate 0.070, 0.073, 0.089 (−8 %); a body of revolution leaves one (the torus
    * 0.041 then 0.345: −12 %; the carotid 0.034 then 0.136: −8 %), the vertebra none (0.24). */
  double min_observability_third = 0.06;
  /** Leave a single sweep unchanged (with a note): one whose frames are nearly parallel (sweepDirection's coherence
    * >= 0.9). Measured on the simulator's phantoms: a single sweep gains nothing on average (CD-L1 −3 … +7 %) and a
    * perfectly tracked one loses up to 5 %, while views from several directions gain 13–37 % (docs/method.md, "Pose
    * refinement"). What -refine_poses auto, the tools' default, sets. */
  bool only_several_views = false;
  /** Also one correction of ImageToProbe common to all frames (a rigid motion in the probe frame, about the image
    * centre), under a prior of calibration_sigma_mm / _deg per axis: what a calibration error adds to every frame
    * alike, which the frames' own priors would otherwise pay for once per frame. Views from several directions make
    * it observable (a single sweep's frames share one orientation, so it cannot be told from their poses). */
  bool refine_calibration = false;
  double calibration_sigma_mm = 2.0, calibration_sigma_deg = 2.0;
  std::uint64_t seed = 1;
  /** Throws std::invalid_argument naming the setting. */
  void validate () const;
};

struct PoseRefinementRound
{
  std::size_t points = 0;         ///< boundary points within max_distance of the round's surface
  double residual_mm = 0;         ///< J before the round (the mean capped distance of the boundary to the surface)…
  double residual_after_mm = 0;   ///< …and after it (with the surface rebuilt from the corrected poses)
  bool accepted = false;
  double rms_corner_change_mm = 0;  ///< the round's change of the image corners, RMS over the frames
};

/** What refineSweepPoses did. A correction C maps the output frame to itself: the refined image → output matrix of
  * frame i is C_i · (the input's). */
struct PoseRefinementResult
{
  std::vector<std::size_t> frames;              ///< the refined frames' indices in the sequence
  std::vector<Eigen::Matrix4d> corrections;     ///< per entry of `frames`
  /** With refine_calibration: D, the refined ImageToProbe being D · ImageToProbe (applyPoseCorrections puts it in
    * every frame's transform); identity otherwise. */
  Eigen::Matrix4d image_to_probe_correction = Eigen::Matrix4d::Identity ();
  bool calibration_refined = false;
  /** Input → refined image corners, per frame the RMS over its four corners; RMS and largest over the frames. */
  double rms_corner_change_mm = 0, max_corner_change_mm = 0;
  double residual_before_mm = 0, residual_after_mm = 0;  ///< J with the input's and with the refined poses
  std::vector<PoseRefinementRound> rounds;
  bool refined = false;      ///< false: the poses are left as they were (see note)
  bool interrupted = false;  ///< stopped by the callback: the best rounds so far are kept
  double observability = 0;  ///< see PoseRefinementOptions::min_observability
  std::vector<double> observability_spectrum;  ///< all six eigenvalues over the largest, ascending
  double coherence = 0;      ///< how parallel the frames are (sweepDirection): 1 one sweep, 1/2 two orthogonal views
  /** The priors used (the options', or those the pose smoothing gave): per axis, mm and degrees. */
  double position_sigma_mm = 0, rotation_sigma_deg = 0, step_sigma_mm = 0, step_sigma_deg = 0;
  std::string note;          ///< why the poses were left unchanged, empty otherwise
  std::size_t boundary_points = 0;
  double seconds = 0;
};

/** Refines the frames' poses of a sweep so that its mask boundaries agree on one surface: alternates (1) the surface
  * of the corrected sweep (majority vote, closing, smoothing, marching cubes — the grid learner's warm start) with
  * (2) a fit of one rigid correction per frame (about the image's centre) that moves each frame's boundary
  * points onto that surface (point-to-plane, Huber), under the tracker's noise model: a Gaussian prior on each
  * correction and on its change between consecutive frames (frames more than 5 median frame intervals apart, e.g.
  * sweeps of a multi-view sequence, are not tied). A round is kept only if the boundaries then agree better with the
  * surface rebuilt from them (J falls by min_improvement); the refinement stops when none does or the corners move by
  * less than tolerance_mm. Not observable from one sweep: a motion shared by neighbouring frames that the surface
  * can follow (along a tube's axis, a slow bend of the whole sweep) — the prior keeps those at zero; views from
  * other directions constrain them. `keep_going` (optional) is asked between rounds; false stops with the rounds so
  * far. Throws std::invalid_argument on bad options, no usable frame or empty masks. */
PoseRefinementResult refineSweepPoses (const MaskSequence &sequence, const PoseRefinementOptions &options = {},
                                       const std::function<bool ()> &keep_going = {});

/** The sequence with the refinement's corrections applied to the transforms Eq. 1 uses (ProbeToTracker; with the
  * reference frame, through ReferenceToTracker; or a frame's ImageToReference). */
void applyPoseCorrections (MaskSequence &sequence, const PoseRefinementResult &refinement);

/** The poses' error against a per-frame reference transform (e.g. the simulator's "TrueProbeToTracker"): the image
  * corners through `mapper`'s ImageToProbe and each frame's ProbeToTracker against the same through the reference. */
struct PoseError
{
  std::size_t frames = 0;  ///< frames with both transforms valid
  double rms_corner_mm = 0, max_corner_mm = 0, mean_corner_mm = 0;
  /** RMS after the one rigid motion of the whole sweep that fits the corners best: the part of the error that bends
    * the reconstruction (what is left moves it rigidly, and no single sweep can see that). */
  double nonrigid_rms_corner_mm = 0;
};
/** Frames lacking either transform are left out; frames = 0 when none has both. */
PoseError poseErrorAgainst (const TrackedSequence &sequence, const Eigen::Matrix4d &image_to_probe,
                            const std::string &reference = "TrueProbeToTracker", const std::string &pose = "ProbeToTracker");
/** One line: frames, rounds, J before → after, the image corners' change (RMS, max), seconds; or why the poses were
  * left unchanged. */
std::string poseRefinementSummary (const PoseRefinementResult &r);
/** refined, note, frames, rounds (J, points, accepted, corner change), residual_before/after_mm, corner change
  * (rms, max), observability, seconds; with `error_before` and `error_after` (frames > 0: the sequence carries
  * reference poses), "pose_error_before" and "pose_error_after" (image corners against them, mm). */
Json poseRefinementJson (const PoseRefinementResult &r, const PoseError &error_before = {}, const PoseError &error_after = {});

} // namespace pcl_neural_sdf
