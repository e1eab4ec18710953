/*
 * pcl_neural_sdf — neural implicit surface reconstruction for freehand 3D ultrasound.
 * BSD-3-Clause.
 */
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** What the field is. */
enum class FieldType
{
  Mlp,  ///< the paper's: an MLP, trained with LibTorch on any device
  Grid  ///< SDF values on a regular grid, trilinear, trained on the CPU without a network (docs/method.md)
};

/** How a cloud larger than SamplingOptions::downsample_limit is reduced before sampling. */
enum class DownsampleMethod
{
  FarthestPoint,  ///< the reference code: farthest-point samples of each size in fps_sizes, concatenated
  Random          ///< the paper's text: a seeded random subset of sum(fps_sizes) points
};

/** Which SDF values the discriminator of OSC-ADL judges against the on-surface prior 0. */
enum class AdversarialSamples
{
  Queries,   ///< the reference code: s at the batch's queries, off the surface as well as on it
  Projected, ///< s at the pulled queries q′ = q − s·∇s/‖∇s‖, which the pull loss places on the surface
  /** s at the cloud's boundary points (boundaryPoints in query_sampling.h): in a volumetric cloud only these are on
    * the surface, so the prior s = 0 is true where it is judged (docs/method.md). */
  Boundary
};

/** The adversarial game of OSC-ADL. */
enum class AdversarialLoss
{
  LeastSquares, ///< the reference: a sigmoid discriminator, (D(0) − 1)² + D(s)², generator (D(s) − 1)²
  /** A critic without the sigmoid, every layer spectrally normalised (Lipschitz ≤ 1), judging s/σ̄ (σ̄ the mean query
    * spread), the hinge loss relu(1 − D(0)) + relu(1 + D(s/σ̄)), generator −D(s/σ̄): its gradient cannot vanish as
    * the saturated sigmoid's does, nor exceed 1/σ̄. */
  Hinge
};

/** How the discriminator's layers start. */
enum class DiscriminatorInit
{
  Reference,  ///< the reference implementation's values. They saturate the sigmoid (D ≡ 0), so OSC-ADL has no gradient: docs/method.md
  Default     ///< LibTorch's Linear init (Kaiming-uniform): D starts near 0.5 and the adversarial term acts
};

/** Whether NeuralImplicitSurface moves its mesh onto the points (MeshingOptions::project). */
enum class ProjectionMode
{
  Automatic,  ///< where the grid read the cloud as surface points ("surface" or "oriented"), not as voxels of a solid
  On,
  Off
};

/** Whether NeuralImplicitSurface cuts its mesh back to the data (MeshingOptions::trim). */
enum class TrimMode
{
  Automatic,  ///< where more than a tenth of the faces lie farther than trim_distance from the points (an open scan)
  On,
  Off
};

/** What the grid field's warm start takes the cloud for. */
enum class CloudKind
{
  Automatic,   ///< decided from the data: a surface where the occupancy is a shell around an empty cavity
  Volumetric,  ///< points filling a solid (voxels of a segmentation): the occupancy is the object
  Surface,     ///< points on a closed surface (a scan, a CAD part's samples): the surface runs through their middle
  /** points with normals (SdfTrainer's normals): the sign from the points' tangent planes, so no inside is needed
    * (Automatic takes it for an open scan: where the normals' mean is 0.2 long or more, or nothing is enclosed) */
  Oriented
};

// Each struct below holds the settings of one concern, with validate () naming the first one out of range. Lengths
// marked "normalised" are in the unit box the cloud is mapped to ([-0.5, 0.5]³ along its largest extent); lengths
// marked "input" are in the input cloud's units (mm for ultrasound). The defaults are those of preset "grid", the
// learner a CPU runs by default; the network's and the discriminator's are the reference code's (preset "funsr").

/** Where the training queries come from (QuerySampler). */
struct SamplingOptions
{
  /** Train on the cloud's boundary points only (boundaryPoints in query_sampling.h: a volumetric cloud's outer layer;
    * every point of a surface cloud), as the freehand tools' -spc does with voxels. On a clean dense solid the
    * interior points, as pull targets, draw the zero level inward (docs/changelog.md, "Clean dense clouds"); on the sweeps the interior
    * holds the sign. Network only: the grid finds its own targets. */
  bool boundary_only = false;
  int knn_k = 10;                ///< σ of a point = distance to its k-th neighbour (self excluded)
  double sigma_scale = 1.0;      ///< queries ~ p + sigma_scale·σ·N(0, I)
  int queries_per_point = 10;
  int uniform_queries = 0;       ///< drawn from the union of the two lattices below
  int inner_lattice = 70;        ///< n³ lattice on [-0.5, 0.5]³ (normalised)
  int outer_lattice = 50;        ///< n³ lattice on [-1, 1]³ (normalised)
  std::size_t downsample_limit = 60000;  ///< clouds with more points are downsampled
  std::vector<int> fps_sizes{5000, 15000};
  DownsampleMethod downsample_method = DownsampleMethod::Random;

  void validate () const;
};

/** The terms of the loss: the pull loss, the sign consistency constraint (SCC, Eq. 5) and the on-surface
  * adversarial constraint (OSC-ADL). */
struct LossOptions
{
  bool squared_pull = false;     ///< ‖q′−t‖² (paper Eq. 4) instead of ‖q′−t‖ (reference code)
  bool use_scc = true;           ///< sign consistency constraint (Eq. 5)
  bool use_adl = false;          ///< on-surface constraint with adversarial learning (networks only)
  double lambda_scc = 0.005;
  /** When > 0, SCC's weight in point spacings: λ_scc = lambda_scc_spacing × the training points' median
    * nearest-neighbour distance (normalised), instead of lambda_scc. SCC's optimum pushes the surface ≈ λ_scc
    * normalised units outward (docs/method.md), i.e. λ_scc × the cloud's largest extent; in spacings the push is the
    * same number of voxels on any size. 0 = off (every preset). */
  double lambda_scc_spacing = 0.0;
  double lambda_adv = 0.005;
  bool half_adversarial = false; ///< the paper's ½ factors in L_G and L_D (the code has none)
  AdversarialSamples adversarial_samples = AdversarialSamples::Queries;
  AdversarialLoss adversarial_loss = AdversarialLoss::LeastSquares;

  /** SCC's weight for training points of this median nearest-neighbour distance (normalised units): lambda_scc, or
    * lambda_scc_spacing × spacing when that is set. */
  double sccWeight (double spacing) const;
  void validate () const;
};

/** The SDF network (field = Mlp): 3 → hidden_layers × hidden_width (ReLU) → 1. */
struct NetworkOptions
{
  int hidden_layers = 8;
  int hidden_width = 256;
  int skip_layer = 4;          ///< layer whose input is concat(h, x)/√2; < 0 disables the skip
  bool weight_norm = true;     ///< w = g·v/‖v‖ per output row on every layer
  double init_radius = 0.5;    ///< geometric init: the initial zero set is a sphere of this radius (normalised)
  /** Before the pull loss: this many steps fitting the network to the signed distance of the cloud's occupancy (the
    * grid field's start, closed by GridOptions::close, blurred by warm_start_blur cells), so which side is inside
    * comes from the data, not from the initial sphere (a ring around the box centre — the atlas's canal — stayed
    * filled). 0 = off (the reference's start). Skipped, with TrainingReport::warm_start_skipped, when that grid cannot
    * be built. */
  int warm_start_steps = 0;
  double warm_start_blur = 1.0;

  /** hidden_layers = n; a skip layer beyond the smaller network moves to its middle (none below 2 layers), as a
    * network made shallower without naming its skip keeps one. */
  void setHiddenLayers (int n);
  void validate () const;
};

/** OSC-ADL's discriminator: 1 → hidden_layers × width (LeakyReLU) → 1, sigmoid (or a critic: LossOptions). */
struct DiscriminatorOptions
{
  int hidden_layers = 3;
  int width = 256;
  double leaky_slope = 0.2;
  DiscriminatorInit init = DiscriminatorInit::Reference;
  double learning_rate = 1e-3;

  void validate () const;
};

/** The grid field (field = Grid) and its warm start from the cloud's occupancy. No reference exists: the defaults
  * were chosen on simulated sweeps and checked on held-out ones (docs/benchmarks.md, "Freehand sweeps"). */
struct GridOptions
{
  double cell = 1.0;           ///< grid spacing, in units of the cloud's point spacing (median nearest-neighbour distance)
  double lambda_smooth = 0.1;  ///< weight of the smoothness term: mean over the queries' cell corners of (cell · ∇²s)²
  /** Before training, the initial signed distance (from the cloud's occupancy) is blurred by a Gaussian of this σ,
    * in cells (0 = off): small tunnels and pits of the input close, as a network's smoothness closes them. 2, not 3:
    * on sweeps whose poses are smoothed the ripples are smaller, and 3 cells dissolved a scapula's thin blade. */
  double init_blur = 2.0;
  /** Blur the warm start's occupancy (1 inside, 0 outside) instead of its signed distance, and take the signed
    * distance of the blurred occupancy near the surface: thin parts thin less than with the distance blurred. Off: it
    * shrinks convex shapes by the full σ²·H and opened a hole in a thin blade (docs/changelog.md, "Blurring the occupancy"). */
  bool blur_occupancy = false;
  /** The warm start's blur along sweep_direction (its part tangent to the surface), as a multiple of init_blur
    * (nothing without a direction). Tracking jitter moves whole frames within their planes, so its ripple varies
    * from frame to frame only; within a frame the masks' shape is as imaged (docs/changelog.md, "Blurring along the sweep"). */
  double sweep_blur = 1.25;
  /** The direction in which the sweep's frames follow each other (any length; input frame): FreehandReconstruction
    * sets it from a sequence's poses (sweepDirection: the frames' common normal) when they are near parallel; zero
    * (a point cloud, several views) = none. Used only by sweep_blur. */
  std::array<double, 3> sweep_direction{{0, 0, 0}};
  /** The warm start's occupancy is closed (dilated, then eroded) by a ball of this radius, in point spacings: gaps of
    * missing frames and dropout holes narrower than twice it are bridged (0 = off). 2: where a majority vote thins a
    * blade, 1 left holes in it. */
  double close = 2.0;
  /** A smaller closing tried first, in point spacings (negative = off): the warm start closes by it instead of by
    * close when its surface has the same pieces and genus as close's (marching cubes of each start at the grid's
    * nodes). A smaller closing fills less of the sweep's ripple and of concavities; close stays where it is needed,
    * where the smaller one leaves a thin plate with holes or a cloud's gap open (docs/method.md). */
  double close_min = 1.0;
  /** A smaller blur of the warm start, in cells (negative = off; needs close_min): used instead of init_blur when, at
    * this blur, the starts of both closings have the same pieces and genus and those differ from the chosen start's —
    * a feature the data show at either closing that the larger blur took away (a 1.6 mm arch cut). A noise tunnel
    * does not pass: the larger closing fills it. */
  double blur_min = 1.0;
  /** Boundary points farther than this from the warm start's zero level, in cells, are not targets (0 = all are). */
  double target_band = 3.0;
  /** The grid field's reading of the cloud. A volumetric cloud's start is its closed occupancy. A surface cloud's is
    * the mid-surface of a shell around the points — the smallest radius of those tried (the volumetric closing's,
    * then 4, 6 and 9 point spacings) whose shell encloses an empty cavity — so the zero level runs through the
    * middle of noisy points, not along their outer side; every point near it is a target. Automatic: surface where
    * more than a tenth of what the volumetric start's occupancy encloses is empty, or where the volumetric start
    * encloses nothing and a wider shell does (docs/method.md, "Surface clouds"); oriented (by the points' normals,
    * where given, else estimated: estimateOrientedNormals) where neither encloses anything, or where a cloud without
    * normals reads as a solid but is no voxel lattice and its estimated normals agree on one side (a noisy open scan).
    * A scan without normals (no voxel lattice) is also oriented where it is clean (its points' spread along their
    * estimated normals under 0.2 point spacings), or closes into a solid without a cavity (a thin part) under 0.6;
    * closing into a solid above that, or where the closing's solid keeps more of its points near its surface than
    * the shell's mid-surface (a thin arch the shell drops), it is a surface cloud started from that solid with its
    * zero level moved to the points' median (docs/method.md, "Which reading a scan gets"). */
  CloudKind cloud_kind = CloudKind::Automatic;
  /** At most this many pull steps where the cloud is read as surface points ("surface" or "oriented"; 0 = the
    * schedule's): their mesh is moved onto the points afterwards (MeshingOptions::project), and on the surface-scan
    * matrix 100 steps gave 0.995x the 400 steps' exact CD-L1 (0.94–1.06x) in 30–60 % less time (docs/benchmarks.md,
    * "Surface clouds"). */
  int surface_iterations = 100;
  /** Neighbours per point of the normals estimated for a cloud that has none (CloudKind::Oriented, or Automatic on a
    * cloud that is no voxel lattice): PCA of that many points or fewer (the scale of least variation), signs agreed
    * along a spanning tree (estimateOrientedNormals). */
  int normal_neighbours = 20;

  void validate () const;
};

/** The optimiser and its schedule. For the grid, the rate is in SDF units per step. */
struct ScheduleOptions
{
  int iterations = 400;
  int batch_size = 5000;
  int batch_residue_classes = 10; ///< a batch = batch_size random queries of one random residue class mod this
  double learning_rate = 1e-4;
  int warmup_iterations = 0;      ///< linear warm-up, then cosine decay to 0
  double adam_beta1 = 0.9;
  double adam_beta2 = 0.999;
  /** Convergence detection, 0 = off (the reference runs its whole schedule). After warm-up, every plateau_window
    * steps the window's mean pull loss is compared with the previous window's; once it improved by less than
    * plateau_tolerance (relative), the learning rate decays linearly to 0 over one more window and training ends. */
  int plateau_window = 0;
  double plateau_tolerance = 0.01;

  void validate () const;
};

/** Marching cubes of the learned field (SdfMesher, meshField). */
struct MeshingOptions
{
  int resolution = 192;           ///< grid cells along the padded box's largest extent (cubic voxels)
  /** Cells no larger than this, input units (mm; 0 = off): the resolution is raised (up to 2048) where the padded
    * box's largest extent over `resolution` is more. Off by default: on the simulated sweeps a mesh at the voxel size
    * (0.5 mm instead of 192 cells' 0.7–1.25 mm) changed the grid learner's exact mean distance by −0.6 … +0.3 %, for 5×
    * the triangles and +2.2 s of meshing on a 240 mm bone (docs/benchmarks.md, "Large sweeps"). */
  double max_cell = 0;
  double padding = 0.05;          ///< box padding on each side, as a fraction of the cloud's largest extent
  double iso_level = 0.0;         ///< level of the extracted surface, input units
  double band_factor = 1.0;       ///< coarse-to-fine: refine cells with |sdf| < band_factor × cell diagonal
  bool close_at_boundary = true;  ///< treat the box border as outside so meshes are always closed
  /** Turn the field's cavities inside before marching cubes (SdfMesher::setFillCavities): a region of f > iso that
    * the box border does not reach is an inward-facing shell inside the solid. The pull loss cannot tell inside from
    * outside, so a gap inside the cloud (a lost frame's slab, a dropout hole) can become one (docs/method.md). A
    * solid imaged by filled masks has none. Off in the reference presets (the field as the reference meshes it). */
  bool fill_cavities = true;
  /** Remove the mesh's closed pieces that enclose less than this many cubes of the training cloud's point spacing
    * (SdfField::pointSpacing; 0 = keep all). A piece smaller than one voxel cannot be imaged by the cloud: such a
    * crumb is one grid node the pull loss turned inside near an edge. Off in the reference presets, and for a field
    * file that does not record its spacing. */
  double min_piece_volume = 1.0;
  /** Cut the mesh back to the data (trimMeshToPoints in meshing/mesh_trimming.h): faces farther than trim_distance
    * point spacings from every input point are removed, leaving an open mesh over what was scanned. A learned field
    * closes an open scan (one view of an object, a wall, terrain) into a blob; a closed scan's mesh follows its
    * points everywhere and loses nothing. Automatic: where more than a tenth of the faces are that far. */
  TrimMode trim = TrimMode::Automatic;
  double trim_distance = 3.0;     ///< point spacings (SdfField::pointSpacing)
  /** Move the mesh's vertices onto the points' surface (projectMeshOntoPoints in meshing/mesh_projection.h): a
    * quadratic fitted to the points around each vertex, on the largest neighbourhood the noise allows. The grid
    * field is trilinear over cells of one point spacing and rounds what curves within a cell; with the projection
    * the default is within 1.5x of pcl::Poisson given true normals on 15 of 18 closed test scans (5 before), better
    * on 10 (docs/benchmarks.md, "Surface clouds"). Automatic: for a cloud the grid read as surface points; a volumetric cloud (ultrasound
    * voxels: the surface is the solid's boundary, not a layer of points) keeps the field's mesh. */
  ProjectionMode project = ProjectionMode::Automatic;
  double project_confidence = 1.5;  ///< MeshProjectionOptions::confidence
  double project_max_radius = 15.0; ///< MeshProjectionOptions::max_radius, point spacings

  void validate () const;
};

/** Every setting of the learner and its mesher, by concern. A default-constructed SdfOptions is preset "grid" —
  * what NeuralImplicitSurface and the tools run on a CPU; SdfPresets (sdf_presets.h) holds the named settings,
  * "auto" and its fallback. */
struct SdfOptions
{
  FieldType field = FieldType::Grid;
  SamplingOptions sampling;
  LossOptions losses;
  NetworkOptions network;
  DiscriminatorOptions discriminator;
  GridOptions grid;
  ScheduleOptions schedule;
  MeshingOptions meshing;

  // ---- runtime ----------------------------------------------------------------------------------------
  std::uint64_t seed = 2024;
  std::string device = "cpu";     ///< "cpu", "cuda" or "cuda:N"
  int threads = 0;                ///< 0 = all cores

  /** Every part's validate (), and the rules between them. Throws std::invalid_argument naming the first setting
    * that is out of range. */
  void validate () const;
};

} // namespace pcl_neural_sdf
