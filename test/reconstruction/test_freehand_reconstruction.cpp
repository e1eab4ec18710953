// The freehand pipeline as a library class: sequence (+ calibration) or cloud → voxel cloud → mesh by either method.
#include "test_shapes.h"

#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>
#include <pcl_neural_sdf/io/plus_config.h>
#include <pcl_neural_sdf/io/cloud_io.h>
#include <pcl_neural_sdf/reconstruction/freehand_reconstruction.h>
#include <pcl_neural_sdf/simulation/sweep_simulator.h>
#include <pcl_neural_sdf/freehand/sweep_direction.h>
#include <pcl_neural_sdf/sdf/sdf_presets.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <set>
#include <tuple>
#include <unistd.h>

using namespace pcl_neural_sdf;

namespace
{
/** A sphere (r = 12 mm) swept with mild corruption, 0.25 mm pixels, 0.5 mm between frames. */
const SimulatedSweep &
sphereSweep ()
{
  static const SimulatedSweep sw = [] {
    SweepSettings s;
    s.pixel_spacing_mm = 0.25;
    s.frame_spacing_mm = 0.5;
    s.corruption = SweepCorruption::preset ("mild");
    return simulateSweep (*Phantom::builtIn ("sphere"), s);
  }();
  return sw;
}

/** The sweep's sequence with its reported calibration as the ImageToProbe field of every frame. */
MaskSequence
sphereSequence (const MaskSequenceOptions &options = MaskSequenceOptions ())
{
  TrackedSequence seq = sphereSweep ().sequence;
  for (auto &f : seq.frames)
  {
    f.transforms["ImageToProbe"] = sphereSweep ().image_to_probe_reported;
    f.transform_ok["ImageToProbe"] = true;
  }
  return makeMaskSequence (seq, "sphere", options);
}

double
meanDistanceToSphere (const pcl::PolygonMesh &mesh)
{
  const Eigen::Vector3d centre = SweepSettings ().phantom_offset_mm;
  const auto v = test_shapes::meshVertices (mesh);
  double mean = 0;
  for (const auto &p : v)
    mean += std::fabs ((p.getVector3fMap ().cast<double> () - centre).norm () - 12.0) / double (v.size ());
  return mean;
}

std::string
scratch (const std::string &name)
{
  return testing::TempDir () + "/pns_freehand_" + std::to_string (::getpid ()) + "_" + name;
}
} // namespace

TEST (FreehandReconstruction, IsoSurfaceOfASequenceIsTheClosedSphereWithEveryPhaseReported)
{
  FreehandReconstruction r;
  r.setOptions (FreehandReconstructionOptions::preset ("iso"));
  std::vector<std::string> started, finished;
  FreehandReconstruction::PhaseEvents events;
  events.started = [&] (const std::string &key, const std::string &) { started.push_back (key); };
  events.finished = [&] (const std::string &key, double s, const std::string &) {
    EXPECT_GE (s, 0.0);
    finished.push_back (key);
  };
  r.setPhaseEvents (events);
  r.setInputSequence (sphereSequence ());
  pcl::PolygonMesh mesh;
  r.reconstruct (mesh);
  const auto t = computeMeshTopology (mesh);
  EXPECT_EQ (t.components, 1u) << t.summary ();
  EXPECT_EQ (t.genus, 0);
  EXPECT_TRUE (t.watertight);
  EXPECT_LT (meanDistanceToSphere (mesh), 0.5);
  const std::vector<std::string> phases{"eq1", "voxelising", "meshing"};
  EXPECT_EQ (started, phases);
  EXPECT_EQ (finished, phases);
  const FreehandReport &rep = r.getReport ();
  EXPECT_TRUE (rep.from_sequence);
  EXPECT_EQ (rep.occupancy, OccupancyRule::majority);  // automatic: a sequence votes
  EXPECT_EQ (rep.mask_stats.frames_used, sphereSweep ().sequence.frames.size ());
  EXPECT_EQ (rep.mask_points, r.getMaskPoints ()->size ());
  EXPECT_EQ (rep.voxels, r.getVoxelCloud ()->size ());
  EXPECT_GT (rep.voxels, 1000u);
  EXPECT_EQ (rep.phases.size (), 3u);
  EXPECT_GT (rep.seconds ("voxelising"), 0.0);
  EXPECT_EQ (rep.seconds ("training"), 0.0);
}

TEST (FreehandReconstruction, FramesFreedOfTheirPixelsAfterEq1GiveTheSameMesh)
{
  // keep_images false: the frames' pixels are freed once Eq. 1 has their runs; the mesh is the one with them kept,
  // the poses stay, and voxelising again reuses the runs.
  pcl::PolygonMesh kept, freed;
  FreehandReconstructionOptions o = FreehandReconstructionOptions::preset ("iso");
  FreehandReconstruction a;
  a.setOptions (o);
  a.setInputSequence (sphereSequence ());
  a.reconstruct (kept);
  EXPECT_FALSE (a.getSequence ()->sequence.frames.front ().pixels.empty ());
  o.keep_images = false;
  FreehandReconstruction b;
  b.setOptions (o);
  b.setInputSequence (sphereSequence ());
  b.reconstruct (freed);
  EXPECT_EQ (freed.polygons.size (), kept.polygons.size ());
  EXPECT_EQ (freed.cloud.data, kept.cloud.data);
  for (const TrackedFrame &f : b.getSequence ()->sequence.frames)
  {
    ASSERT_TRUE (f.pixels.empty ());
    EXPECT_NE (f.validTransform ("ProbeToTracker"), nullptr);
  }
  const std::size_t voxels = b.getVoxelCloud ()->size ();
  b.computeVoxelCloud ();
  EXPECT_EQ (b.getVoxelCloud ()->size (), voxels);
  EXPECT_EQ (b.getReport ().mask_points, a.getReport ().mask_points);
}

TEST (FreehandReconstruction, VoxelOptionsChangeTheCloudAsTheyShould)
{
  auto voxels = [] (const VoxelisationOptions &v) {
    FreehandReconstructionOptions o = FreehandReconstructionOptions::preset ("iso");
    o.voxels = v;
    FreehandReconstruction r;
    r.setOptions (o);
    r.setInputSequence (sphereSequence ());
    r.computeVoxelCloud ();
    EXPECT_EQ (r.getReport ().voxels, r.getVoxelCloud ()->size ());
    return *r.getVoxelCloud ();
  };
  VoxelisationOptions majority, boundary, union_rule, coarse;
  boundary.boundary_only = true;
  union_rule.occupancy = OccupancyRule::union_;
  coarse.voxel_size = 1.0;
  const auto solid = voxels (majority), shell = voxels (boundary);
  // The boundary voxels are some of the solid's: at least the sphere's surface in voxels (3 / r = 1/8 of a sphere
  // of r = 24 voxels), more where the surface is ragged, never most.
  std::set<std::tuple<float, float, float>> in_solid;
  for (const auto &p : solid)
    in_solid.insert ({p.x, p.y, p.z});
  for (const auto &p : shell)
    ASSERT_TRUE (in_solid.count ({p.x, p.y, p.z})) << "a boundary voxel that is not occupied";
  EXPECT_LT (shell.size (), solid.size () * 3 / 4);
  EXPECT_GT (shell.size (), solid.size () / 8);
  EXPECT_GT (voxels (union_rule).size (), solid.size ()) << "the union of the masks is dilated by the tracking noise";
  const double n = double (solid.size ()), c = double (voxels (coarse).size ());
  EXPECT_GT (c, n / 8) << "twice the voxel: an eighth of the voxels, plus the partly covered ones";
  EXPECT_LT (c, n / 4);
}

TEST (FreehandReconstruction, TheGridLearnerMeshesASolidFromItsOuterLayersAsFromEveryVoxel)
{
  // The sweep's grid learner is given the voxels within 10 of an empty one (OccupancyVolume::occupiedShell): its
  // start is a flood fill from outside and its targets lie next to empty nodes near the start's surface, so the
  // interior changes nothing. A ball of 40 voxels' radius, 0.5 mm voxels, blurred along a sweep direction.
  OccupancyVolume ball;
  ball.dims = Eigen::Vector3i (90, 90, 90);
  ball.spacing = 0.5;
  ball.counts.assign (90 * 90 * 90, 0);
  for (int k = 0; k < 90; ++k)
    for (int j = 0; j < 90; ++j)
      for (int i = 0; i < 90; ++i)
        ball.counts[ball.index (i, j, k)] = Eigen::Vector3d (i - 44.5, j - 45, k - 45.5).norm () < 40;
  auto cloudOf = [] (const std::vector<Eigen::Vector3d> &centres) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto &c : centres)
      cloud->push_back (pcl::PointXYZ (float (c.x ()), float (c.y ()), float (c.z ())));
    return cloud;
  };
  const auto all = cloudOf (ball.occupiedCentres (1, false)), outer = cloudOf (ball.occupiedShell (1, 10));
  ASSERT_LT (outer->size (), all->size () * 2 / 3);  // 1 − (30/40)³ = 58 %
  EXPECT_EQ (ball.occupiedShell (1, 0).size (), all->size ());
  SdfOptions o = SdfPresets::get ("grid");
  o.grid.cloud_kind = CloudKind::Volumetric;
  o.grid.sweep_direction = {{0.0, 0.6, 0.8}};
  o.grid.sweep_blur = 1.25;
  o.meshing.trim = TrimMode::Off;
  o.schedule.iterations = 120;
  o.threads = 1;
  auto mesh = [&] (const pcl::PointCloud<pcl::PointXYZ>::ConstPtr &cloud) {
    pcl::NeuralImplicitSurface<pcl::PointXYZ> n;
    n.setOptions (o);
    n.setInputCloud (cloud);
    pcl::PolygonMesh m;
    n.reconstruct (m);
    return m;
  };
  const pcl::PolygonMesh from_all = mesh (all), from_outer = mesh (outer);
  ASSERT_GT (from_all.polygons.size (), 1000u);
  ASSERT_EQ (from_all.polygons.size (), from_outer.polygons.size ());
  EXPECT_EQ (from_all.cloud.data, from_outer.cloud.data) << "the vertices differ";
  // The default path of a sweep gives its learner those voxels where they are fewer than nine in ten (a ball of
  // 30 mm, 60 voxels' radius), and the voxel cloud itself where they are most of it (the 12 mm ball, 24 voxels): a
  // copy of nearly every voxel would only be held beside it.
  FreehandReconstructionOptions def;
  def.learner.schedule.iterations = 60;
  def.learner.threads = 1;
  SweepSettings big_settings;
  big_settings.pixel_spacing_mm = 0.5;
  big_settings.frame_spacing_mm = 0.5;
  big_settings.corruption = SweepCorruption::preset ("none");  // no holes inside: its interior is deep
  const SimulatedSweep big = simulateSweep (*Phantom::scaled (Phantom::builtIn ("sphere"), 2.5), big_settings);
  TrackedSequence big_seq = big.sequence;
  for (auto &f : big_seq.frames)
  {
    f.transforms["ImageToProbe"] = big.image_to_probe_reported;
    f.transform_ok["ImageToProbe"] = true;
  }
  FreehandReconstruction d;
  d.setOptions (def);
  d.setInputSequence (makeMaskSequence (big_seq, "big sphere", MaskSequenceOptions ()));
  pcl::PolygonMesh piped;
  d.reconstruct (piped);
  ASSERT_LT (10 * d.getOccupancy ().occupiedShell (1, 10).size (), 9 * d.getVoxelCloud ()->size ());
  EXPECT_EQ (d.getNeuralSurface ().getTrainingReport ().input_points, d.getOccupancy ().occupiedShell (1, 10).size ());
  FreehandReconstruction c;
  c.setOptions (def);
  c.setInputSequence (sphereSequence ());
  pcl::PolygonMesh small_mesh;
  c.reconstruct (small_mesh);
  const std::size_t small_shell = c.getOccupancy ().occupiedShell (1, 10).size ();
  ASSERT_LT (small_shell, c.getVoxelCloud ()->size ()) << "every voxel in the shell: the test proves nothing";
  ASSERT_GE (10 * small_shell, 9 * c.getVoxelCloud ()->size ());
  EXPECT_EQ (c.getNeuralSurface ().getTrainingReport ().input_points, c.getVoxelCloud ()->size ());
}

TEST (FreehandReconstruction, NeuralMethodOnACloudTrainsStopsOnRequestAndMeshesInTheCloudsFrame)
{
  // The sweep's Eq. 1 points as a plain cloud (what a user without PLUS has): union occupancy, no frames.
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  {
    FreehandReconstruction r;
    r.setOptions (FreehandReconstructionOptions::preset ("iso"));
    r.setInputSequence (sphereSequence ());
    r.computeVoxelCloud ();
    *cloud = *r.getVoxelCloud ();
  }
  FreehandReconstructionOptions o = FreehandReconstructionOptions::preset ("small_network");
  o.learner.schedule.iterations = 60;
  o.learner.meshing.resolution = 48;
  o.learner.threads = 1;
  o.voxels.voxel_size = 1.0;
  FreehandReconstruction r;
  r.setOptions (o);
  r.setInputCloud (cloud);
  int calls = 0;
  r.setProgressCallback ([&] (const TrainingProgress &p) { return ++calls < 2 && p.iteration < 60; }, 10);
  pcl::PolygonMesh mesh;
  r.reconstruct (mesh);
  EXPECT_EQ (calls, 2);
  EXPECT_EQ (r.getNeuralSurface ().getTrainingReport ().iterations_run, 20) << "stopped by the callback";
  EXPECT_FALSE (r.getReport ().from_sequence);
  EXPECT_EQ (r.getReport ().occupancy, OccupancyRule::union_);
  EXPECT_GT (mesh.polygons.size (), 100u);
  EXPECT_GT (r.getReport ().seconds ("reconstruction"), 0.0);
  // The mesh lies where the sphere is (the tracker frame of the cloud), roughly: 20 steps is not a surface yet.
  pcl::PointCloud<pcl::PointXYZ> v;
  pcl::fromPCLPointCloud2 (mesh.cloud, v);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero ();
  for (const auto &p : v)
    mean += p.getVector3fMap ().cast<double> () / double (v.size ());
  EXPECT_LT ((mean - SweepSettings ().phantom_offset_mm).norm (), 6.0);
}

TEST (FreehandReconstruction, FilesInAndTheSameResultAsInMemory)
{
  // A written sequence + config read back through loadInput gives the same voxels as the sequence in memory.
  const std::string seq = scratch ("sphere.igs.mha"), cfg = scratch ("sphere_config.xml"), pcd = scratch ("vox.pcd");
  writeTrackedSequence (seq, sphereSweep ().sequence);
  writeConfig (cfg, {{{"Image", "Probe"}, sphereSweep ().image_to_probe_reported}});
  FreehandReconstructionOptions o = FreehandReconstructionOptions::preset ("iso");
  o.input.config_file = cfg;
  FreehandReconstruction from_file;
  from_file.setOptions (o);
  from_file.loadInput (seq);
  from_file.computeVoxelCloud ();
  FreehandReconstruction in_memory;
  in_memory.setOptions (FreehandReconstructionOptions::preset ("iso"));
  in_memory.setInputSequence (sphereSequence ());
  in_memory.computeVoxelCloud ();
  EXPECT_EQ (from_file.getReport ().voxels, in_memory.getReport ().voxels);
  EXPECT_EQ (from_file.getReport ().phases.front ().first, "loading");
  EXPECT_EQ (from_file.getSequence ()->calibration_source, cfg);
  // A cloud file: union occupancy of its points.
  savePointCloud (pcd, *in_memory.getVoxelCloud ());
  FreehandReconstruction cloud;
  cloud.setOptions (FreehandReconstructionOptions::preset ("iso"));
  cloud.loadInput (pcd);
  cloud.computeVoxelCloud ();
  EXPECT_EQ (cloud.getReport ().occupancy, OccupancyRule::union_);
  EXPECT_EQ (cloud.getReport ().mask_points, in_memory.getReport ().voxels);
  // A missing file, and a sequence without any calibration, are errors naming the file.
  try
  {
    FreehandReconstruction r;
    r.loadInput (scratch ("missing.igs.mha"));
    FAIL ();
  }
  catch (const std::exception &e)
  {
    EXPECT_NE (std::string (e.what ()).find ("missing.igs.mha"), std::string::npos) << e.what ();
  }
  try
  {
    FreehandReconstruction r;
    r.loadInput (seq);
    FAIL ();
  }
  catch (const std::exception &e)
  {
    EXPECT_NE (std::string (e.what ()).find ("no ImageToProbe"), std::string::npos) << e.what ();
  }
  for (const auto &f : {seq, cfg, pcd})
    std::remove (f.c_str ());
}

TEST (FreehandReconstruction, BadSettingsAndEmptyMasksAreOneLineErrors)
{
  auto fails = [] (const FreehandReconstructionOptions &o, const std::string &expected) {
    try
    {
      FreehandReconstruction r;
      r.setOptions (o);
      r.setInputSequence (sphereSequence (o.input));
      pcl::PolygonMesh mesh;
      r.reconstruct (mesh);
      ADD_FAILURE () << "no error, expected " << expected;
    }
    catch (const std::exception &e)
    {
      EXPECT_NE (std::string (e.what ()).find (expected), std::string::npos) << e.what ();
      EXPECT_EQ (std::string (e.what ()).find ('\n'), std::string::npos) << e.what ();
    }
  };
  FreehandReconstructionOptions o = FreehandReconstructionOptions::preset ("iso");
  o.voxels.min_count = 3;  // union only, and a sequence votes by default
  fails (o, "union only");
  o = FreehandReconstructionOptions::preset ("iso");
  o.input.clip = {1, 2, 3};
  fails (o, "clip");
  o = FreehandReconstructionOptions::preset ("iso");
  o.input.labels = {7};  // the simulator's masks are 0 / 255
  fails (o, "select no pixel");
  o = FreehandReconstructionOptions::preset ("iso");
  o.iso.iso_level = 1.0;
  fails (o, "iso-level");
  o = FreehandReconstructionOptions::preset ("iso");
  o.voxels.voxel_size = -1;
  fails (o, "voxel size");
  EXPECT_THROW (FreehandReconstructionOptions::preset ("no_such_preset"), std::invalid_argument);
  FreehandReconstruction r;
  pcl::PolygonMesh mesh;
  EXPECT_THROW (r.reconstruct (mesh), std::invalid_argument) << "no input";
  // A degenerate calibration is refused when the sequence is made.
  TrackedSequence seq = sphereSweep ().sequence;
  seq.frames[0].transforms["ImageToProbe"] = Eigen::Matrix4d::Zero ();
  seq.frames[0].transform_ok["ImageToProbe"] = true;
  EXPECT_THROW (makeMaskSequence (seq, "sphere", MaskSequenceOptions ()), std::runtime_error);
}

TEST (FreehandReconstruction, FramesMetresApartAreWarnedAndRefusedBeforeTheGrid)
{
  // Odd frames moved 10 m (a tracking glitch): the jumps are a warning naming the frames, and a sweep spanning
  // metres an error before any voxel grid is made (it took 70+ s on empty space and gave a mesh that cannot be right).
  TrackedSequence seq = sphereSweep ().sequence;
  for (std::size_t i = 0; i < seq.frames.size (); ++i)
  {
    seq.frames[i].transforms["ImageToProbe"] = sphereSweep ().image_to_probe_reported;
    seq.frames[i].transform_ok["ImageToProbe"] = true;
    if (i % 2)
      seq.frames[i].transforms["ProbeToTracker"] (0, 3) += 10000;
  }
  FreehandReconstruction r;
  r.setOptions (FreehandReconstructionOptions::preset ("iso"));
  r.setInputSequence (makeMaskSequence (seq, "jumpy", MaskSequenceOptions ()));
  ASSERT_EQ (r.getReport ().warnings.size (), 1u);
  EXPECT_NE (r.getReport ().warnings[0].find ("frames 0-1"), std::string::npos) << r.getReport ().warnings[0];
  try
  {
    r.computeVoxelCloud ();
    FAIL () << "a 10 m sweep was voxelised";
  }
  catch (const std::runtime_error &e)
  {
    EXPECT_NE (std::string (e.what ()).find ("more than any ultrasound sweep"), std::string::npos) << e.what ();
  }
  EXPECT_FALSE (r.getReport ().seconds ("voxelising") > 0) << "no grid was made";
}

TEST (FreehandReconstruction, ASweepThatDoesNotMoveIsAnInputErrorForEveryMethod)
{
  // Every frame at the first frame's pose (or a single frame): the masks' points lie in one plane. The ISO-surface
  // used to end in "out.ply: not written: the mesh is empty", a network preset in a mesh of nothing real.
  TrackedSequence seq = sphereSweep ().sequence;
  const std::size_t middle = seq.frames.size () / 2;  // a frame through the sphere, so its mask is not empty
  for (auto &f : seq.frames)
  {
    f.transforms["ImageToProbe"] = sphereSweep ().image_to_probe_reported;
    f.transform_ok["ImageToProbe"] = true;
    f.transforms["ProbeToTracker"] = seq.frames[middle].transforms["ProbeToTracker"];
    f.pixels = seq.frames[middle].pixels;
  }
  for (const char *preset : {"iso", "grid", "small_network"})
  {
    FreehandReconstruction r;
    r.setOptions (FreehandReconstructionOptions::preset (preset));
    r.setInputSequence (makeMaskSequence (seq, "still", MaskSequenceOptions ()));
    try
    {
      pcl::PolygonMesh mesh;
      r.reconstruct (mesh);
      FAIL () << preset << ": a sweep without motion was meshed";
    }
    catch (const std::runtime_error &e)
    {
      const std::string what = e.what ();
      EXPECT_EQ (what.find ("still: the points lie in one plane"), 0u) << preset << ": " << what;
      EXPECT_NE (what.find ("1 distinct probe pose"), std::string::npos) << preset << ": " << what;
    }
    EXPECT_FALSE (r.getReport ().seconds ("voxelising") > 0) << "no grid was made";
  }
}
