/*
 * pcl_neural_sdf — neural implicit surface reconstruction for freehand 3D ultrasound.
 * BSD-3-Clause.
 */
#pragma once

#include <pcl_neural_sdf/calibration/nwire_calibration.h>
#include <pcl_neural_sdf/freehand/mask_to_points.h>

#include <pcl/PolygonMesh.h>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
struct SelfCalibrationOptions
{
  double voxel_mm = 0.5;           ///< grid of the intermediate ISO-surfaces
  int hole_radius = 1;             ///< their morphological closing, voxels
  double sigma = 1.0;              ///< their Gaussian smoothing, voxels
  std::size_t max_points = 20000;  ///< mask-boundary points in the fit: a seeded random subset of all of them
  /** Boundary points farther than this from the current surface are left out of a fit: dropout holes and speckle
    * have boundaries too, and they are not the object's. */
  double max_distance_mm = 3.0;
  double robust_scale_mm = 0.5;    ///< Huber loss scale on the point-to-plane residual (<= 0: least squares)
  bool estimate_scale = false;     ///< also refine the pixel scales (usually known from the scanner's depth setting)
  /** Also refine a temporal offset dt between images and tracking (the tracker's latency): a frame's pose is taken
    * at its timestamp + dt, from the probe's velocity over ±velocity_window frames of the same sweep. */
  bool estimate_time_offset = false;
  int velocity_window = 5;
  int rounds = 20;                 ///< reconstruct → fit rounds at most
  int icp_iterations = 3;          ///< closest points ↔ Ceres solves per round
  double tolerance_mm = 0.02;      ///< a round that moves the image corners less than this ends the refinement
  int max_ceres_iterations = 50;
  double min_orientation_spread_deg = 20.0;  ///< below this the problem is reported as poorly conditioned
  std::uint64_t seed = 1;
};

struct SelfCalibrationRound
{
  std::size_t points = 0;         ///< boundary points within max_distance of the round's surface
  double residual_mm = 0;         ///< the consistency J before the round…
  double residual_after_mm = 0;   ///< …and after it (with the surface rebuilt from the new calibration)
  double step = 0;                ///< the fraction of the fitted change taken (1, ½, ¼), 0 when none lowered J
  double corner_change_mm = 0;    ///< the round's largest move of an image corner (probe frame)
  double rotation_change_deg = 0;
  double time_offset_s = 0;       ///< the temporal offset after the round (0 unless estimated)
};

struct SelfCalibrationResult
{
  Eigen::Matrix4d initial = Eigen::Matrix4d::Identity (), image_to_probe = Eigen::Matrix4d::Identity ();
  ImageToProbeParameters initial_parameters, refined;
  double time_offset_s = 0;  ///< with estimate_time_offset: the tracker's latency (pose at timestamp + dt)
  /** initial → refined, in the probe frame: the image centre's move, the largest move of an image corner, the
    * rotation angle. */
  double centre_change_mm = 0, corner_change_mm = 0, rotation_change_deg = 0;
  /** The consistency J: the mean distance (each capped at max_distance) of the mask-boundary points to the surface
    * reconstructed with the initial calibration, and to the one reconstructed with the refined calibration. */
  double residual_before_mm = 0, residual_after_mm = 0;
  std::vector<SelfCalibrationRound> rounds;
  bool converged = false;
  std::size_t frames = 0, mask_points = 0, boundary_points = 0;
  /** How much the probe's orientation varies over the frames, in degrees, about the least-varying direction: a
    * calibration error along a direction that every frame maps alike moves the whole reconstruction rigidly and
    * cannot be seen from the scan. */
  double orientation_spread_deg = 0;
  bool poorly_conditioned = false;
  std::string conditioning_note;
  pcl::PolygonMesh surface;  ///< the ISO-surface of the sweep with the refined calibration (output frame, mm)
};

/** Self-consistency refinement of ImageToProbe: the mask-boundary points of the whole sweep should lie on
  * one surface. Alternates (1) the ISO-surface of all mask points (Eq. 1 with the current calibration, voxel grid,
  * closing, smoothing, marching cubes) with (2) a Ceres point-to-plane fit of the calibration — rotation,
  * translation (and optionally the pixel scales; the shear stays) — that moves the boundary points onto that
  * surface (closest points renewed icp_iterations times). A round's change is taken only when the sweep agrees
  * better with the surface rebuilt from it (J falls; else ½, ¼ of it); the refinement ends when none does or a
  * round moves the image corners by less than tolerance_mm. `mapper` gives the initial ImageToProbe, the output frame, the frame interval and the pixel
  * selection. Needs sweeps from several directions (see orientation_spread_deg). Throws std::invalid_argument on no
  * usable frame, no boundary pixel, or frames that carry only an ImageToReference. */
SelfCalibrationResult refineCalibrationBySelfConsistency (const TrackedSequence &sequence, const MaskToPointCloud &mapper,
                                                          const SelfCalibrationOptions &options = {});

} // namespace pcl_neural_sdf
