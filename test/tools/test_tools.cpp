// The pcl_neural_surface tool: bad input gives a one-line error naming the file, a non-zero exit, and leaves no
// partial file (and never destroys an existing one); Ctrl-C stops training and still writes the mesh.
#include "test_shapes.h"

#include <pcl_neural_sdf/io/tracked_sequence.h>
#include <pcl_neural_sdf/sdf/sdf_presets.h>
#include <pcl_neural_sdf/sdf/sdf_options.h>

#include <gtest/gtest.h>

#include <pcl/io/pcd_io.h>

#include <csignal>
#include <cstdio>
#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

using pcl_neural_sdf::SdfOptions;
using pcl_neural_sdf::SdfPresets;

namespace
{
const std::string kTool = PCL_NEURAL_SURFACE_TOOL;
const std::string kSmall = " -hidden_layers 2 -hidden_width 32 -batch 256 -iterations 20 -warmup 5 -knn 10 "
                           "-queries_per_point 5 -uniform_queries 200 -resolution 24 -threads 1";

struct RunResult
{
  int rc = -1;
  std::string err, out;
};

std::string
slurp (const std::string &path)
{
  std::ifstream f (path);
  std::stringstream ss;
  ss << f.rdbuf ();
  return ss.str ();
}

RunResult
runTool (const std::string &args, const std::string &tool = kTool)
{
  const std::string errfile = ::testing::TempDir () + "pns_tool_stderr_" + std::to_string (::getpid ()),
                    outfile = ::testing::TempDir () + "pns_tool_stdout_" + std::to_string (::getpid ());
  RunResult r;
  const int status = std::system ((tool + " " + args + " >" + outfile + " 2>" + errfile).c_str ());
  r.rc = WIFEXITED (status) ? WEXITSTATUS (status) : -1;
  r.err = slurp (errfile);
  r.out = slurp (outfile);
  std::remove (errfile.c_str ());
  std::remove (outfile.c_str ());
  return r;
}

bool
exists (const std::string &p)
{
  struct stat st;
  return ::stat (p.c_str (), &st) == 0;
}

std::string
dir ()
{
  static const std::string d = [] {
    const std::string p = ::testing::TempDir () + "pns_tools_" + std::to_string (::getpid ());
    ::mkdir (p.c_str (), 0755);
    return p + "/";
  }();
  return d;
}

void
writeText (const std::string &path, const std::string &text)
{
  std::ofstream (path) << text;
}

/** The last line of stderr holds the error, and it is one line naming `needle`. */
void
expectCleanFailure (const RunResult &r, const std::string &needle, const std::string &output)
{
  EXPECT_NE (r.rc, 0);
  EXPECT_NE (r.err.find ("error: "), std::string::npos) << r.err;
  EXPECT_NE (r.err.find (needle), std::string::npos) << r.err;
  const auto line = r.err.substr (r.err.find ("error: "));
  EXPECT_EQ (std::count (line.begin (), line.end (), '\n'), 1) << r.err;
  EXPECT_FALSE (exists (output)) << output;
  // No temporary file left behind either.
  const std::string cmd = "ls -a " + dir () + " | grep -q partial";
  EXPECT_NE (std::system (cmd.c_str ()), 0) << "a partial file was left in " << dir ();
}

std::string
torusFile ()
{
  const std::string p = dir () + "torus.pcd";
  if (!exists (p))
    pcl::io::savePCDFileBinary (p, *test_shapes::solidTorus (6, 2.5, 0.8, Eigen::Vector3d (1, 2, 3)));
  return p;
}
} // namespace

TEST (Tool, HelpListsEveryOptionWithDefault)
{
  const auto r = runTool ("-h");
  EXPECT_EQ (r.rc, 0);
  for (const char *o : {"-preset", "-iterations", "-batch", "-resolution", "-seed", "-device", "-threads", "-no_scc",
                        "-no_adl", "-adl", "-disc_init", "-adl_samples", "-adl_loss", "-plateau", "-plateau_tol", "-iso",
                        "-warm_start", "-warm_start_blur",
                        "-save_model", "-load_model", "-json"})
    EXPECT_NE (r.err.find (o), std::string::npos) << o;
  // The defaults shown are those a plain run on a CPU gets: preset auto = grid, and small_network's for a network's options.
  const SdfOptions grid = SdfPresets::get ("grid"), net = SdfPresets::get ("small_network");
  auto shown = [&r] (const std::string &flag) {
    const auto at = r.err.find ("  " + flag + " ");
    return at == std::string::npos ? std::string () : r.err.substr (at, r.err.find ('\n', at) - at);
  };
  EXPECT_NE (shown ("-iterations").find ("[" + std::to_string (grid.schedule.iterations) + "]"), std::string::npos) << shown ("-iterations");
  EXPECT_NE (shown ("-resolution").find ("[" + std::to_string (grid.meshing.resolution) + "]"), std::string::npos);
  EXPECT_NE (shown ("-hidden_width").find ("[" + std::to_string (net.network.hidden_width) + "]"), std::string::npos) << shown ("-hidden_width");
  EXPECT_NE (shown ("-grid_close_min").find ("[1]"), std::string::npos) << shown ("-grid_close_min");
  EXPECT_NE (r.err.find ("[auto]"), std::string::npos);
}

TEST (Tool, ReconstructsWritesJsonAndRemeshesASavedField)
{
  const std::string out = dir () + "ok.ply", json = dir () + "ok.json", model = dir () + "ok.nsdf";
  auto r = runTool (torusFile () + " " + out + kSmall + " -json " + json + " -save_model " + model);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_TRUE (exists (out));
  std::ifstream jf (json);
  std::stringstream js;
  js << jf.rdbuf ();
  for (const char *k : {"\"settings\"", "\"timings\"", "\"training_s\"", "\"meshing_s\"", "\"final_losses\"",
                        "\"pull\"", "\"mesh_faces\"", "\"genus\""})
    EXPECT_NE (js.str ().find (k), std::string::npos) << k;
  EXPECT_NE (r.err.find ("sampling"), std::string::npos);
  EXPECT_NE (r.err.find ("training"), std::string::npos);
  EXPECT_NE (r.err.find ("meshing"), std::string::npos);
  const std::string out2 = dir () + "remesh.stl";
  r = runTool ("-load_model " + model + " " + out2 + " -resolution 32");
  EXPECT_EQ (r.rc, 0) << r.err;
  EXPECT_TRUE (exists (out2));
}

TEST (Tool, DefaultIsTheGridANetworkOptionOrAReadingTheGridCannotMakeTrainsTheSmallNetwork)
{
  // Preset auto on a CPU: the grid on a solid; small_network when a network's option is given, and where the cloud encloses
  // nothing (an open dome), with a note and the reason in the JSON; -preset grid on the dome is a one-line error.
  const std::string json = dir () + "auto.json";
  auto r = runTool (torusFile () + " " + dir () + "auto.ply -resolution 24 -threads 1 -json " + json);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_NE (slurp (json).find ("\"preset\": \"grid\""), std::string::npos) << slurp (json);
  EXPECT_NE (r.err.find ("grid closing:"), std::string::npos) << r.err;
  EXPECT_NE (slurp (json).find ("\"cloud_kind\": \"volumetric\""), std::string::npos) << slurp (json);
  // Named: the same, and its fallback is small_network with these flags (which -grid_close_min 1.5 does not break).
  r = runTool (torusFile () + " " + dir () + "auto2.ply -preset auto -grid_close_min 1.5 -resolution 24 -threads 1");
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_NE (r.err.find ("grid closing: 1.5 point spacings"), std::string::npos) << r.err;
  r = runTool (torusFile () + " " + dir () + "auto_net.ply" + kSmall + " -json " + json);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_NE (slurp (json).find ("\"preset\": \"small_network\""), std::string::npos) << slurp (json);
  EXPECT_NE (slurp (json).find ("\"hidden_width\": 32"), std::string::npos);

  const std::string dome = dir () + "dome.xyz";
  {
    std::ofstream f (dome);
    for (const auto &p : *test_shapes::openHemisphere (10.0, 3000))
      f << p.x << " " << p.y << " " << p.z << "\n";
  }
  // A reading the grid cannot make (the open dome asked to be read as a closed surface) falls back to the network,
  // which gets the same flags: -iterations and -resolution apply to it as well.
  r = runTool (dome + " " + dir () + "dome.ply -cloud_kind surface -iterations 20 -batch 256 -knn 10 -queries_per_point 5 -uniform_queries 200 "
                      "-resolution 24 -threads 1 -json " + json);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_NE (r.err.find ("note: preset auto trained small_network instead of the grid field"), std::string::npos) << r.err;
  const std::string js = slurp (json);
  EXPECT_NE (js.find ("\"preset\": \"small_network\""), std::string::npos) << js;
  EXPECT_NE (js.find ("\"fallback_reason\""), std::string::npos) << js;
  EXPECT_NE (js.find ("\"iterations\": 20"), std::string::npos) << js;
  expectCleanFailure (runTool (dome + " " + dir () + "dome_grid.ply -preset grid -cloud_kind surface -resolution 24"), "encloses no volume",
                      dir () + "dome_grid.ply");
}

TEST (Tool, ASurfaceCloudIsSaidToBeOneInTheReportAndTheJson)
{
  // Points on a closed sphere (no inside points): the grid reads them as a surface, says so, and no network is used;
  // -cloud_kind volumetric forces the solid reading.
  const std::string cloud = dir () + "sphere_surface.xyz", json = dir () + "surface.json";
  {
    std::ofstream f (cloud);
    const double kPi = 3.14159265358979;
    for (int i = 0; i < 6000; ++i)  // a Fibonacci sphere: even, deterministic
    {
      const double z = 1 - (2 * i + 1) / 6000.0, r = std::sqrt (1 - z * z), phi = i * kPi * (3 - std::sqrt (5.0));
      f << 10 * r * std::cos (phi) << " " << 10 * r * std::sin (phi) << " " << 10 * z << "\n";
    }
  }
  auto r = runTool (cloud + " " + dir () + "surface.ply -resolution 32 -threads 1 -json " + json);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_NE (r.err.find ("grid warm start: a surface cloud"), std::string::npos) << r.err;
  EXPECT_EQ (r.err.find ("note: preset auto trained small_network"), std::string::npos) << r.err;
  const std::string js = slurp (json);
  EXPECT_NE (js.find ("\"cloud_kind\": \"surface\""), std::string::npos) << js;
  EXPECT_NE (js.find ("\"shell_radius\""), std::string::npos) << js;
  r = runTool (cloud + " " + dir () + "solid.ply -cloud_kind volumetric -resolution 32 -threads 1 -json " + json);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_NE (slurp (json).find ("\"cloud_kind\": \"volumetric\""), std::string::npos) << slurp (json);
  expectCleanFailure (runTool (cloud + " " + dir () + "bad.ply -cloud_kind hollow"), "-cloud_kind", dir () + "bad.ply");
}

TEST (Tool, AnOpenScanWithNormalsIsLearnedByTheGridAndTrimmed)
{
  // The dome of the test above, its outward normals in the file: the grid takes its sign from them (no network), the
  // mesh is cut back to the data; with -ignore_normals the grid estimates normals from the points instead.
  const std::string dome = dir () + "dome_normals.xyz", json = dir () + "dome_normals.json";
  {
    std::ofstream f (dome);
    for (const auto &p : *test_shapes::openHemisphere (10.0, 3000))
      f << p.x << " " << p.y << " " << p.z << " " << p.x / 10 << " " << p.y / 10 << " " << p.z / 10 << "\n";
  }
  auto r = runTool (dome + " " + dir () + "dome_normals.ply -resolution 32 -threads 1 -json " + json);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_NE (r.err.find ("points with normals"), std::string::npos) << r.err;
  EXPECT_NE (r.err.find ("grid warm start: the points' tangent planes, by the cloud's normals"), std::string::npos) << r.err;
  EXPECT_NE (r.err.find ("trimmed to the data"), std::string::npos) << r.err;
  EXPECT_EQ (r.err.find ("note: preset auto trained small_network"), std::string::npos) << r.err;
  const std::string js = slurp (json);
  EXPECT_NE (js.find ("\"cloud_kind\": \"oriented\""), std::string::npos) << js;
  EXPECT_EQ (js.find ("\"faces_trimmed\": 0,"), std::string::npos) << js;
  EXPECT_NE (js.find ("\"normals\": \"given\""), std::string::npos) << js;
  r = runTool (dome + " " + dir () + "dome_ignored.ply -ignore_normals -preset grid -resolution 32 -threads 1 -json " + json);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_NE (r.err.find ("by normals estimated from the points"), std::string::npos) << r.err;
  EXPECT_NE (r.err.find ("trimmed to the data"), std::string::npos) << r.err;
  EXPECT_NE (slurp (json).find ("\"normals\": \"estimated\""), std::string::npos) << slurp (json);
}

TEST (Tool, UnreadableMissingOrCorruptInput)
{
  const std::string out = dir () + "never.ply";
  expectCleanFailure (runTool (dir () + "missing.pcd " + out + kSmall), "missing.pcd", out);
  writeText (dir () + "corrupt.pcd", "this is not a PCD file\n\x01\x02");
  expectCleanFailure (runTool (dir () + "corrupt.pcd " + out + kSmall), "corrupt.pcd", out);
  writeText (dir () + "bad.xyz", "1 2 3\n4 five 6\n");
  expectCleanFailure (runTool (dir () + "bad.xyz " + out + kSmall), "bad.xyz", out);
  expectCleanFailure (runTool (dir () + "cloud.las " + out + kSmall), "cloud.las", out);
}

TEST (Tool, EmptyNanAndTooFewPoints)
{
  const std::string out = dir () + "never.ply";
  writeText (dir () + "empty.xyz", "# no points\n");
  expectCleanFailure (runTool (dir () + "empty.xyz " + out + kSmall), "empty", out);
  std::string nan;
  for (int i = 0; i < 50; ++i)
    nan += std::to_string (i) + " " + std::to_string (i % 7) + " " + (i == 20 ? "nan" : std::to_string (i % 3)) + "\n";
  writeText (dir () + "nan.xyz", nan);
  expectCleanFailure (runTool (dir () + "nan.xyz " + out + kSmall), "non-finite", out);
  writeText (dir () + "few.xyz", "0 0 0\n1 0 0\n0 1 0\n0 0 1\n");
  expectCleanFailure (runTool (dir () + "few.xyz " + out + kSmall), "few.xyz", out);
}

TEST (Tool, UnwritableOutputUnknownOptionAndBadValues)
{
  expectCleanFailure (runTool (torusFile () + " /nonexistent_dir_pns/out.ply" + kSmall), "/nonexistent_dir_pns/out.ply",
                      "/nonexistent_dir_pns/out.ply");
  const std::string out = dir () + "never.ply";
  expectCleanFailure (runTool (torusFile () + " " + dir () + "out.xyzw" + kSmall), "out.xyzw", dir () + "out.xyzw");
  expectCleanFailure (runTool (torusFile () + " " + out + kSmall + " -frobnicate 3"), "-frobnicate", out);
  expectCleanFailure (runTool (torusFile () + " " + out + kSmall + " -iterations lots"), "-iterations", out);
  expectCleanFailure (runTool (torusFile () + " " + out + kSmall + " -preset magic"), "magic", out);
  expectCleanFailure (runTool (torusFile () + " " + out + kSmall + " -device cuda:3"), "cuda", out);
  expectCleanFailure (runTool ("-load_model " + dir () + "nothing.nsdf " + out), "nothing.nsdf", out);
}

TEST (Tool, FailureNeverDestroysAnExistingOutput)
{
  const std::string out = dir () + "keep.ply";
  writeText (out, "precious");
  writeText (dir () + "nan2.xyz", "0 0 0\nnan 1 1\n");
  const auto r = runTool (dir () + "nan2.xyz " + out + kSmall);
  EXPECT_NE (r.rc, 0);
  std::ifstream f (out);
  std::string s;
  std::getline (f, s);
  EXPECT_EQ (s, "precious");
}

TEST (Tool, CtrlCStopsTrainingAndStillWritesTheMesh)
{
  const std::string out = dir () + "interrupted.ply", json = dir () + "interrupted.json";
  int pipefd[2];
  ASSERT_EQ (::pipe (pipefd), 0);
  const pid_t pid = ::fork ();
  ASSERT_GE (pid, 0);
  if (pid == 0)
  {
    ::dup2 (pipefd[1], STDERR_FILENO);
    ::close (pipefd[0]);
    const std::string cmd = "exec " + kTool + " " + torusFile () + " " + out +
                            " -hidden_layers 2 -hidden_width 32 -batch 256 -knn 10 -queries_per_point 5"
                            " -uniform_queries 200 -resolution 24 -threads 1 -iterations 100000000 -progress 10 -json " +
                            json;
    ::execl ("/bin/sh", "sh", "-c", cmd.c_str (), static_cast<char *> (nullptr));
    _exit (127);
  }
  ::close (pipefd[1]);
  // Wait for the first progress lines, then interrupt.
  std::string seen;
  char buf[256];
  while (seen.find ("iter") == std::string::npos || std::count (seen.begin (), seen.end (), '\n') < 3)
  {
    const ssize_t n = ::read (pipefd[0], buf, sizeof buf);
    if (n <= 0)
      break;
    seen.append (buf, n);
  }
  ::kill (pid, SIGINT);
  ssize_t n;
  while ((n = ::read (pipefd[0], buf, sizeof buf)) > 0)
    seen.append (buf, n);
  int status = 0;
  ::waitpid (pid, &status, 0);
  ::close (pipefd[0]);
  ASSERT_TRUE (WIFEXITED (status)) << seen;
  EXPECT_EQ (WEXITSTATUS (status), 0) << seen;
  EXPECT_TRUE (exists (out));
  EXPECT_NE (seen.find ("interrupted"), std::string::npos) << seen;
  std::ifstream jf (json);
  std::stringstream js;
  js << jf.rdbuf ();
  EXPECT_NE (js.str ().find ("\"stopped_early\": true"), std::string::npos) << js.str ();
}

// ---- the freehand tools -------------------------------------------------------------------------------------

namespace
{
const std::string kSimulate = PCL_US_SIMULATE_TOOL, kReconstruct = PCL_US_RECONSTRUCT_TOOL, kIso = PCL_ISO_SURFACE_TOOL;

std::string
simulatedSphere ()
{
  const std::string d = dir () + "sim";
  if (!exists (d + "/sphere.igs.mha"))
  {
    const auto r = runTool (d + " -phantom sphere -corruption mild -pixel_spacing 0.4 -frame_spacing 1", kSimulate);
    EXPECT_EQ (r.rc, 0) << r.err;
  }
  return d;
}
} // namespace

TEST (FreehandTools, SimulateThenReconstructIsoAndNeural)
{
  const std::string d = simulatedSphere ();
  ASSERT_TRUE (exists (d + "/sphere.igs.mha"));
  ASSERT_TRUE (exists (d + "/sphere_config.xml"));
  ASSERT_TRUE (exists (d + "/sphere_truth.ply"));
  const std::string seq = d + "/sphere.igs.mha -config " + d + "/sphere_config.xml";
  // Frames 1 mm apart on a 0.5 mm grid leave empty layers: the ISO-surface needs a closing of 2 voxels.
  auto r = runTool (seq + " " + d + "/iso.ply -method iso -hole_radius 2 -json " + d + "/iso.json -save_volume " + d +
                        "/occ.vti -save_cloud " + d + "/vpc.pcd",
                    kReconstruct);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_TRUE (exists (d + "/iso.ply"));
  EXPECT_TRUE (exists (d + "/occ.vti"));
  EXPECT_TRUE (exists (d + "/vpc.pcd"));
  EXPECT_NE (r.err.find ("1 component(s), genus 0"), std::string::npos) << r.err;
  std::string small = kSmall;
  small.replace (small.find ("-knn 10"), 7, "-knn 5");  // an option is given once
  r = runTool (seq + " " + d + "/neural.ply -spc -grid 1" + small, kReconstruct);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_TRUE (exists (d + "/neural.ply"));
  r = runTool (seq + " " + d + "/iso2.stl -sigma 0.5", kIso);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_TRUE (exists (d + "/iso2.stl"));
}

TEST (FreehandTools, RefinePosesWritesTheRefinedSequenceAndItsReport)
{
  // Two crossing views of the vertebra with 1 mm / 0.5 degree tracking noise: the refinement runs, reports and
  // writes the sequence it reconstructed from (the simulator's true poses travel with it).
  const std::string d = dir () + "refine";
  auto r = runTool (d + " -phantom vertebra -views 0:0,90:0 -corruption mild -tracking_noise_mm 1 -tracking_noise_deg 0.5 "
                        "-pixel_spacing 0.4 -frame_spacing 1",
                    kSimulate);
  ASSERT_EQ (r.rc, 0) << r.err;
  const std::string seq = d + "/vertebra.igs.mha -config " + d + "/vertebra_config.xml", json = d + "/refine.json",
                    saved = d + "/refined.igs.mha";
  r = runTool (seq + " " + d + "/refined.ply -method iso -grid 0.8 -save_sequence " + saved + " -json " + json,
               kReconstruct);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_NE (r.err.find ("Refining the poses"), std::string::npos) << r.err;
  EXPECT_NE (r.err.find ("image corners off the true poses"), std::string::npos) << r.err;
  const std::string js = slurp (json);
  for (const char *key : {"\"pose_refinement\"", "\"refined\": true", "\"pose_error_before\"", "\"pose_error_after\"",
                          "\"rms_corner_change_mm\"", "\"refining_poses_s\""})
    EXPECT_NE (js.find (key), std::string::npos) << key << " in " << js;
  using pcl_neural_sdf::readTrackedSequence;
  const pcl_neural_sdf::TrackedSequence in = readTrackedSequence (d + "/vertebra.igs.mha"), out = readTrackedSequence (saved);
  ASSERT_EQ (in.frames.size (), out.frames.size ());
  EXPECT_FALSE (out.frames[10].transforms.at ("ProbeToTracker").isApprox (in.frames[10].transforms.at ("ProbeToTracker")));
  EXPECT_TRUE (out.frames[10].transforms.at ("TrueProbeToTracker").isApprox (in.frames[10].transforms.at ("TrueProbeToTracker")));

  // A single sweep is left as tracked by default (it gains nothing), silently; asked to refine anyway, every fourth
  // frame of the sphere's sweep is too short a sweep: a warning, the poses as they were, the mesh made.
  const std::string s = simulatedSphere (), sphere = s + "/sphere.igs.mha -config " + s + "/sphere_config.xml ";
  r = runTool (sphere + d + "/sphere.ply -method iso -hole_radius 2 -json " + json, kReconstruct);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_EQ (r.err.find ("warning: "), std::string::npos) << r.err;
  EXPECT_NE (slurp (json).find ("\"refined\": false"), std::string::npos);
  r = runTool (sphere + d + "/sphere.ply -method iso -hole_radius 2 -grid 2 -skip 4 -refine_poses on", kReconstruct);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_NE (r.err.find ("warning: "), std::string::npos) << r.err;
  EXPECT_NE (r.err.find ("too short to refine"), std::string::npos) << r.err;
  EXPECT_TRUE (exists (d + "/sphere.ply"));

  // A point cloud has no poses; a sequence written as a mesh is no sequence.
  expectCleanFailure (runTool (torusFile () + " " + d + "/never.ply -refine_poses on", kReconstruct), "-refine_poses",
                      d + "/never.ply");
  expectCleanFailure (runTool (seq + " " + d + "/never.ply -method iso -save_sequence " + d + "/seq.ply", kReconstruct),
                      "seq.ply", d + "/never.ply");
}

TEST (FreehandTools, GridSweepBlurNamesItsDirectionOrSaysItDidNothing)
{
  // A sequence has a sweep direction (the simulator sweeps along x); the tool says which and writes it to the JSON.
  // A point cloud has none: -grid_sweep_blur then does nothing, and the tool says so instead of staying silent.
  const std::string d = simulatedSphere ();
  ASSERT_TRUE (exists (d + "/sphere.igs.mha"));
  const std::string seq = d + "/sphere.igs.mha -config " + d + "/sphere_config.xml", json = d + "/sweep.json",
                    cloud = d + "/sweep_vpc.pcd";
  auto r = runTool (seq + " " + d + "/sweep.ply -preset grid -grid_sweep_blur 1.5 -json " + json + " -save_cloud " + cloud,
                    kReconstruct);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_NE (r.err.find ("blurred 1.50x along the sweep ("), std::string::npos) << r.err;
  EXPECT_EQ (r.err.find ("did nothing"), std::string::npos) << r.err;
  const std::string js = slurp (json);
  EXPECT_NE (js.find ("\"sweep_direction\""), std::string::npos);
  EXPECT_NE (js.find ("\"sweep_coherence\""), std::string::npos);
  r = runTool (cloud + " " + d + "/sweep_cloud.ply -preset grid -grid_sweep_blur 1.5");
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_NE (r.err.find ("-grid_sweep_blur did nothing"), std::string::npos) << r.err;
}

TEST (FreehandTools, BadSequencesAndOptionsAreClearErrors)
{
  const std::string d = simulatedSphere ();
  const std::string out = dir () + "never.ply";
  // No calibration given and none in the sequence.
  expectCleanFailure (runTool (d + "/sphere.igs.mha " + out + " -method iso", kReconstruct), "ImageToProbe", out);
  // A truncated sequence.
  {
    std::ifstream in (d + "/sphere.igs.mha", std::ios::binary);
    std::string all ((std::istreambuf_iterator<char> (in)), std::istreambuf_iterator<char> ());
    writeText (dir () + "cut.igs.mha", all.substr (0, all.size () * 2 / 3));
  }
  expectCleanFailure (runTool (dir () + "cut.igs.mha -config " + d + "/sphere_config.xml " + out + " -method iso", kReconstruct),
                      "cut.igs.mha", out);
  // Labels that select nothing: an empty mask set.
  expectCleanFailure (runTool (d + "/sphere.igs.mha -config " + d + "/sphere_config.xml " + out + " -method iso -labels 7", kReconstruct),
                      "select no pixel", out);
  // A degenerate calibration.
  writeText (dir () + "zero.xml", "<PlusConfiguration><CoordinateDefinitions><Transform From=\"Image\" To=\"Probe\" "
                                  "Matrix=\"0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 1\"/></CoordinateDefinitions></PlusConfiguration>");
  expectCleanFailure (runTool (d + "/sphere.igs.mha -config " + dir () + "zero.xml " + out + " -method iso", kReconstruct),
                      "degenerate", out);
  expectCleanFailure (runTool (d + "/sphere.igs.mha -config " + dir () + "missing.xml " + out, kReconstruct), "missing.xml", out);
  expectCleanFailure (runTool (d + "/sphere.igs.mha -config " + d + "/sphere_config.xml " + out + " -method magic", kReconstruct),
                      "-method", out);
  // Union-only options with the (default) majority vote: said, not silently ignored.
  expectCleanFailure (runTool (d + "/sphere.igs.mha -config " + d + "/sphere_config.xml " + out + " -method iso -min_count 3", kReconstruct),
                      "-occupancy union only", out);
  expectCleanFailure (runTool (dir () + "simx -phantom teapot", kSimulate), "teapot", out);
}

// ---- the evaluation tools -----------------------------------------------------------------------------------

TEST (EvaluationTools, DistanceAndTopologyOfASimulatedReconstruction)
{
  const std::string d = simulatedSphere ();
  const std::string kDist = PCL_MESH_DISTANCE_TOOL, kTopo = PCL_MESH_TOPOLOGY_TOOL;
  auto r = runTool (d + "/sphere.igs.mha -config " + d + "/sphere_config.xml " + d + "/eval_iso.ply -method iso -hole_radius 2",
                    kReconstruct);
  ASSERT_EQ (r.rc, 0) << r.err;
  const std::string out = d + "/eval";
  r = runTool (d + "/eval_iso.ply " + d + "/sphere_truth.ply -samples 5000 -repeats 2 -json " + out + ".json -color " + out +
                   "_col.ply -vtp " + out + ".vtp -align",
               kDist);
  ASSERT_EQ (r.rc, 0) << r.err;
  for (const char *f : {".json", "_col.ply", ".vtp"})
    EXPECT_TRUE (exists (out + f)) << f;
  std::ifstream jf (out + ".json");
  std::stringstream js;
  js << jf.rdbuf ();
  EXPECT_NE (js.str ().find ("\"CD-L1\""), std::string::npos);
  r = runTool (d + "/sphere_truth.ply -json " + out + "_topo.json", kTopo);
  ASSERT_EQ (r.rc, 0) << r.err;
  std::ifstream tf (out + "_topo.json");
  std::stringstream ts;
  ts << tf.rdbuf ();
  EXPECT_NE (ts.str ().find ("\"genus\": 0"), std::string::npos) << ts.str ();
  // -largest 1 -o: the reconstruction's largest piece alone, which then has one component.
  r = runTool (d + "/eval_iso.ply -largest 1 -o " + out + "_main.ply", kTopo);
  ASSERT_EQ (r.rc, 0) << r.err;
  r = runTool (out + "_main.ply -json " + out + "_main.json", kTopo);
  ASSERT_EQ (r.rc, 0) << r.err;
  std::ifstream mf (out + "_main.json");
  std::stringstream ms;
  ms << mf.rdbuf ();
  const auto at = ms.str ().find ("\"components\": ");
  ASSERT_NE (at, std::string::npos) << ms.str ();
  EXPECT_EQ (std::stol (ms.str ().substr (at + 14)), 1) << ms.str ();
  expectCleanFailure (runTool (d + "/eval_iso.ply -largest 1", kTopo), "-largest needs -o", "");
  // Bad meshes: a clear one-line error naming the file.
  writeText (dir () + "garbage.ply", "garbage");
  const std::string never = dir () + "never.json";
  expectCleanFailure (runTool (dir () + "garbage.ply " + d + "/sphere_truth.ply -json " + never, kDist), "garbage.ply", never);
  expectCleanFailure (runTool (dir () + "absent.stl -json " + never, kTopo), "absent.stl", never);
  writeText (dir () + "quad.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                                  "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                  "0 0 0\n1 0 0\n0 1 0\n1 1 0\n4 0 1 3 2\n");
  expectCleanFailure (runTool (dir () + "quad.ply -json " + never, kTopo), "only triangles", never);
}

TEST (EvaluationTools, CurvatureContourOverlapAndPictures)
{
  const std::string d = simulatedSphere ();
  const std::string kCurv = PCL_MESH_CURVATURE_TOOL, kOverlap = PCL_CONTOUR_OVERLAP_TOOL, kRender = PCL_MESH_RENDER_TOOL;
  auto r = runTool (d + "/sphere_truth.ply -csv " + d + "/curv.csv -kde " + d + "/kde.csv -json " + d + "/curv.json", kCurv);
  ASSERT_EQ (r.rc, 0) << r.err;
  std::ifstream cj (d + "/curv.json");
  std::stringstream cs;
  cs << cj.rdbuf ();
  EXPECT_NE (cs.str ().find ("\"euler_characteristic\": 2"), std::string::npos) << cs.str ();
  // The true surface against the sequence's own (mildly corrupted) masks overlaps well.
  r = runTool (d + "/sphere_truth.ply " + d + "/sphere.igs.mha -config " + d + "/sphere_config.xml -csv " + d +
                   "/overlap.csv -json " + d + "/overlap.json",
               kOverlap);
  ASSERT_EQ (r.rc, 0) << r.err;
  std::ifstream oj (d + "/overlap.json");
  std::stringstream os;
  os << oj.rdbuf ();
  const auto pos = os.str ().find ("\"dice\": ");
  ASSERT_NE (pos, std::string::npos);
  EXPECT_GT (std::atof (os.str ().c_str () + pos + 8), 0.85) << os.str ();
  expectCleanFailure (runTool (d + "/sphere_truth.ply " + d + "/sphere.igs.mha -json " + dir () + "never.json", kOverlap),
                      "-config", dir () + "never.json");
  // Pictures need a display or xvfb-run.
  if (!std::getenv ("DISPLAY") && !exists ("/usr/bin/xvfb-run"))
    GTEST_SKIP () << "no display and no xvfb-run";
  r = runTool (d + "/sphere_truth.ply " + d + "/render.png -gt " + d + "/sphere_truth.ply -title test", kRender);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_TRUE (exists (d + "/render.png"));
  r = runTool ("-kde " + d + "/kde.csv " + d + "/kde.png", kRender);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_TRUE (exists (d + "/kde.png"));
}

namespace
{
const std::string kCalibrate = PCL_US_CALIBRATE_TOOL;
const std::string kPlus = PNS_SHARED_DATA;
} // namespace

TEST (FreehandTools, RealBModeSequenceIsRefusedAndReadWithAThreshold)
{
  const std::string mha = kPlus + "/SpinePhantomFreehand.igs.mha",
                    cfg = kPlus + "/PlusDeviceSet_SpinePhantomFreehandReconstructionOnly.xml";
  if (!exists (mha))
    GTEST_SKIP () << "no ../shared/data/plus";
  const std::string out = dir () + "spine.ply";
  const std::string args = mha + " -config " + cfg + " -frame reference " + out;
  // Read as a mask it would be the box of the imaged volume: refused, naming the file and its grey levels.
  expectCleanFailure (runTool (args, kReconstruct), "grey levels", out);
  expectCleanFailure (runTool (args + " -method iso", kReconstruct), "-threshold T", out);
  // Told which pixels are the object, it runs (bright echoes: not a segmentation, but what the user asked for).
  const auto r = runTool (args + " -method iso -threshold 200 -grid 1", kReconstruct);
  EXPECT_EQ (r.rc, 0) << r.err;
  EXPECT_TRUE (exists (out));
}

TEST (CalibrationTool, NWireOnRealFcalDataWritesAPlusConfig)
{
  const std::string results = kPlus + "/FreehandCalibration3NWires_fCal2.0.results.xml",
                    config = kPlus + "/PlusDeviceSet_fCal_Sim_SpatialCalibration_2.0.xml";
  const std::string out = dir () + "ImageToProbe.xml", json = dir () + "calib.json";
  if (!exists (results))
    GTEST_SKIP () << "no ../shared/data/plus";
  const auto r = runTool ("-mode nwire -results " + results + " -config " + config + " -o " + out + " -json " + json, kCalibrate);
  ASSERT_EQ (r.rc, 0) << r.err;
  std::ifstream f (out);
  std::stringstream ss;
  ss << f.rdbuf ();
  EXPECT_NE (ss.str ().find ("<Transform From=\"Image\" To=\"Probe\" Matrix=\""), std::string::npos) << ss.str ();
  std::ifstream jf (json);
  std::stringstream js;
  js << jf.rdbuf ();
  EXPECT_NE (js.str ().find ("\"plus_mean_mm\""), std::string::npos);
  EXPECT_NE (js.str ().find ("\"corner_distance_to_plus_mm\""), std::string::npos);
  // The setting is chosen by cross-validation and the report says which and why.
  EXPECT_NE (js.str ().find ("\"cross_validated_mm\""), std::string::npos);
  EXPECT_NE (js.str ().find ("\"reason\""), std::string::npos);
  EXPECT_NE (r.out.find ("Cross-validation"), std::string::npos) << r.out;
  EXPECT_NE (r.out.find ("Choice: "), std::string::npos) << r.out;
  EXPECT_NE (r.out.find ("shift"), std::string::npos) << r.out;
  // Explicit settings override it.
  const auto given = runTool ("-mode nwire -results " + results + " -config " + config + " -robust 1 -shear on -residual middle -folds 0",
                              kCalibrate);
  ASSERT_EQ (given.rc, 0) << given.err;
  EXPECT_NE (given.out.find ("Huber 1 mm, 9 parameters, middle wire (not cross-validated)"), std::string::npos) << given.out;
}

TEST (CalibrationTool, BadInputIsAOneLineError)
{
  const std::string out = dir () + "never.xml";
  expectCleanFailure (runTool ("-mode nwire -results " + dir () + "nothere.xml -config " + dir () + "nothere_cfg.xml -o " + out,
                               kCalibrate),
                      "nothere", out);
  expectCleanFailure (runTool ("-mode stylus -o " + out, kCalibrate), "stylus", out);
  expectCleanFailure (runTool ("-mode nwire -o " + out, kCalibrate), "-results", out);
  const std::string nwire = "-mode nwire -results r.xml -config c.xml -o " + out;
  expectCleanFailure (runTool (nwire + " -shear sometimes", kCalibrate), "-shear", out);
  expectCleanFailure (runTool (nwire + " -residual planes", kCalibrate), "-residual", out);
  expectCleanFailure (runTool (nwire + " -robust huge", kCalibrate), "-robust", out);
  expectCleanFailure (runTool (nwire + " -folds 1", kCalibrate), "-folds", out);
  writeText (dir () + "corrupt.xml", "<ProbeCalibrationResult><oops>");
  const std::string cfg = kPlus + "/PlusDeviceSet_fCal_Sim_SpatialCalibration_2.0.xml";
  if (exists (cfg))
    expectCleanFailure (runTool ("-mode nwire -results " + dir () + "corrupt.xml -config " + cfg + " -o " + out, kCalibrate),
                        "corrupt.xml", out);
}

// ---- 3D Slicer: --xml descriptions, and the command line Slicer builds from them ----
namespace
{
const std::string kSchema = PNS_SHARED_DATA "/../slicer/ModuleDescription.xsd";

struct SlicerTool
{
  std::string path, name;
};

std::vector<SlicerTool>
slicerTools ()
{
  return {{kReconstruct, "pcl_us_reconstruct"}, {kIso, "pcl_iso_surface"}, {PCL_MESH_DISTANCE_TOOL, "pcl_mesh_distance"},
          {PCL_MESH_TOPOLOGY_TOOL, "pcl_mesh_topology"}, {kCalibrate, "pcl_us_calibrate"}};
}

std::string
moduleXml (const std::string &tool)
{
  const auto r = runTool ("--xml", tool);
  EXPECT_EQ (r.rc, 0) << r.err;
  return r.out;
}

/** The schema as Slicer's SlicerExecutionModel ships it does not compile in libxml2 (enumerationType declares an
  * attribute after its complexContent) and allows one <element> per enumeration, while every Slicer drop-down has
  * several. Those two lines are corrected in a copy, nothing else; a schema without the defects is used as it is. */
std::string
usableSchema ()
{
  std::string xsd = slurp (kSchema);
  const std::string misplaced = "      </xsd:complexContent>\n      <xsd:attribute name=\"hidden\" type=\"xsd:boolean\"/>\n",
                    single = "<xsd:element name=\"element\" type=\"xsd:string\"/>";
  if (xsd.find (misplaced) != std::string::npos)
    xsd.replace (xsd.find (misplaced), misplaced.size (), "      </xsd:complexContent>\n");
  if (xsd.find (single) != std::string::npos)
    xsd.replace (xsd.find (single), single.size (), "<xsd:element name=\"element\" type=\"xsd:string\" maxOccurs=\"unbounded\"/>");
  const std::string path = dir () + "ModuleDescription.usable.xsd";
  writeText (path, xsd);
  return path;
}

struct SlicerParameter
{
  std::string tag, name, flag, value, channel, extensions;
  int index = -1;
};

std::string
field (const std::string &body, const std::string &tag)
{
  const std::size_t a = body.find ("<" + tag + ">");
  if (a == std::string::npos)
    return "";
  const std::size_t b = body.find ("</" + tag + ">", a);
  return body.substr (a + tag.size () + 2, b - a - tag.size () - 2);
}

/** Every parameter of a description, in order (a small reader for the flat XML the tools print). */
std::vector<SlicerParameter>
slicerParameters (const std::string &xml)
{
  std::vector<SlicerParameter> out;
  for (const char *tag : {"boolean", "integer", "double", "string", "string-enumeration", "file", "geometry", "table"})
  {
    const std::string open = std::string ("<") + tag, close = std::string ("</") + tag + ">";
    for (std::size_t a = xml.find (open); a != std::string::npos; a = xml.find (open, a + 1))
    {
      const char next = xml[a + open.size ()];
      if (next != '>' && next != ' ')
        continue;  // <string-enumeration> when looking for <string>
      const std::size_t b = xml.find (close, a);
      const std::string head = xml.substr (a, xml.find ('>', a) - a), body = xml.substr (a, b - a);
      SlicerParameter p;
      p.tag = tag;
      p.name = field (body, "name");
      p.flag = field (body, "longflag");
      p.value = field (body, "default");
      p.channel = field (body, "channel");
      const std::string idx = field (body, "index");
      p.index = idx.empty () ? -1 : std::stoi (idx);
      const std::size_t e = head.find ("fileExtensions=\"");
      if (e != std::string::npos)
        p.extensions = head.substr (e + 16, head.find ('"', e + 16) - e - 16);
      out.push_back (p);
    }
  }
  return out;
}

std::string
quoted (const std::string &s)
{
  return "'" + s + "'";
}

/** The command line Slicer builds: "--flag value" for every flagged parameter with a value (booleans only when true,
  * empty strings left out), then the index parameters in order. `set`: what the user chose in the GUI. */
std::string
slicerCommandLine (const std::vector<SlicerParameter> &params, const std::map<std::string, std::string> &set,
                   const std::vector<std::string> &indexed)
{
  std::string cmd;
  for (const auto &p : params)
  {
    if (p.flag.empty ())
      continue;
    const auto it = set.find (p.flag);
    const std::string v = it != set.end () ? it->second : p.value;
    if (p.tag == "boolean")
      cmd += v == "true" ? " --" + p.flag : "";
    else if (!v.empty ())
      cmd += " --" + p.flag + " " + quoted (v);
  }
  for (const auto &f : indexed)
    cmd += " " + quoted (f);
  return cmd;
}
} // namespace

TEST (SlicerModule, EveryDescriptionValidatesAgainstTheSchema)
{
  if (!exists (kSchema))
    GTEST_SKIP () << "no ../shared/data/slicer";
  if (std::system ("xmllint --version >/dev/null 2>&1") != 0)
    GTEST_SKIP () << "no xmllint (libxml2-utils)";
  const std::string xsd = usableSchema ();
  for (const auto &t : slicerTools ())
  {
    const std::string xml = moduleXml (t.path), file = dir () + t.name + ".xml";
    writeText (file, xml);
    const int rc = std::system (("xmllint --noout --schema " + xsd + " " + file + " 2>" + file + ".log").c_str ());
    EXPECT_EQ (rc, 0) << t.name << ": " << slurp (file + ".log");
    EXPECT_NE (xml.find (t.name == "pcl_us_calibrate" ? "<category>Ultrasound.Calibration</category>"
                                                       : "<category>Ultrasound.Surface reconstruction</category>"),
               std::string::npos)
        << t.name;
    // Enumerations for the choices, ranges for numbers.
    EXPECT_NE (xml.find ("<string-enumeration>"), std::string::npos) << t.name;
  }
  const std::string rec = moduleXml (kReconstruct);
  EXPECT_NE (rec.find ("<element>neural_pull</element>"), std::string::npos);
  EXPECT_NE (rec.find ("<element>funsr</element>"), std::string::npos);
  EXPECT_NE (rec.find ("<constraints><minimum>0.01</minimum><maximum>100</maximum>"), std::string::npos);  // -grid
  // Tools without a Slicer description say so.
  EXPECT_NE (runTool ("--xml", kSimulate).rc, 0);
}

TEST (SlicerModule, DescriptionFlagsAreTheHelpFlags)
{
  for (const auto &t : slicerTools ())
  {
    std::set<std::string> xml_flags, help_flags;
    for (const auto &p : slicerParameters (moduleXml (t.path)))
      if (!p.flag.empty ())
        xml_flags.insert ("-" + p.flag);
    std::istringstream help (runTool ("-h", t.path).err);
    std::string line;
    while (std::getline (help, line))
      if (line.size () > 3 && line.compare (0, 3, "  -") == 0 && line.compare (0, 4, "  --") != 0)
        help_flags.insert (line.substr (2, line.find (' ', 2) - 2));
    help_flags.erase ("-h");
    EXPECT_FALSE (xml_flags.empty ()) << t.name;
    EXPECT_EQ (xml_flags, help_flags) << t.name;
  }
}

TEST (SlicerModule, ToolsRunAsSlicerCallsThem)
{
  const std::string d = simulatedSphere ();
  const std::string seq = d + "/sphere.igs.mha", cfg = d + "/sphere_config.xml", truth = d + "/sphere_truth.ply";
  const std::string out = dir () + "slicer out/";  // Slicer's temporary folders can hold spaces
  ::mkdir (out.c_str (), 0755);
  auto firstExtension = [] (const SlicerParameter &p) { return p.extensions.substr (0, p.extensions.find (',')); };
  // Each tool as Slicer runs it: every default of its description, what a user sets in the GUI, files in and out.
  struct Case
  {
    std::string tool, name;
    std::map<std::string, std::string> set;
    std::vector<std::string> inputs;
  };
  const std::vector<Case> cases{
      {kReconstruct, "pcl_us_reconstruct", {{"config", cfg}, {"iterations", "30"}, {"threads", "1"}}, {seq}},
      {kIso, "pcl_iso_surface", {{"config", cfg}, {"hole_radius", "2"}, {"spc", "false"}}, {seq}},
      {kIso, "pcl_iso_surface_iso", {{"config", cfg}, {"hole_radius", "2"}, {"space", "ras"}}, {seq}},
      {PCL_MESH_DISTANCE_TOOL, "pcl_mesh_distance", {{"samples", "3000"}, {"align", "true"}, {"space", "lps"}}, {"ISO", truth}},
      {PCL_MESH_TOPOLOGY_TOOL, "pcl_mesh_topology", {{"table", out + "topology.csv"}}, {"ISO"}},
      {kCalibrate, "pcl_us_calibrate", {{"mode", "self"}, {"config", cfg}, {"rounds", "2"}, {"o", out + "self.xml"}}, {seq}},
  };
  std::string iso_model;
  for (const auto &c : cases)
  {
    const auto params = slicerParameters (moduleXml (c.tool));
    std::vector<SlicerParameter> indexed;
    for (const auto &p : params)
      if (p.index >= 0)
        indexed.push_back (p);
    std::sort (indexed.begin (), indexed.end (), [] (const auto &a, const auto &b) { return a.index < b.index; });
    std::vector<std::string> files;
    std::size_t next_input = 0;
    for (const auto &p : indexed)
      if (p.channel == "input")
      {
        ASSERT_LT (next_input, c.inputs.size ()) << c.name;
        files.push_back (c.inputs[next_input] == "ISO" ? iso_model : c.inputs[next_input]);
        ++next_input;
      }
      else
        files.push_back (out + c.name + "_" + p.name + firstExtension (p));
    const auto r = runTool (slicerCommandLine (params, c.set, files), c.tool);
    ASSERT_EQ (r.rc, 0) << c.name << ": " << r.err;
    for (std::size_t i = 0; i < indexed.size (); ++i)
    {
      if (indexed[i].channel == "output")
      {
        EXPECT_TRUE (exists (files[i])) << files[i];
      }
    }
    if (c.name == "pcl_iso_surface")
      iso_model = files.back ();
    if (c.name == "pcl_iso_surface_iso")  // -space ras: the VTK title says so
    {
      EXPECT_NE (slurp (files.back ()).find ("SPACE=RAS"), std::string::npos);
    }
    if (c.name == "pcl_mesh_distance")
    {
      const std::string vtp = slurp (files[2]);
      EXPECT_NE (vtp.find ("Name=\"distance\""), std::string::npos);
      EXPECT_NE (vtp.find ("Name=\"SPACE\""), std::string::npos);
      const std::string csv = slurp (files[3]);
      EXPECT_EQ (csv.rfind ("metric,mean,std,all_samples\n", 0), 0u) << csv;
      EXPECT_NE (csv.find ("\nCD-L1,"), std::string::npos) << csv;
    }
    if (c.name == "pcl_mesh_topology")
    {
      EXPECT_NE (slurp (out + "topology.csv").find (",1,2,0,0,yes,"), std::string::npos) << slurp (out + "topology.csv");
    }
    if (c.name == "pcl_us_calibrate")
    {
      EXPECT_TRUE (exists (out + "self.xml"));
    }
  }
}

TEST (SlicerModule, OptionValuesAreCheckedAgainstTheirDocs)
{
  const std::string d = simulatedSphere (), never = dir () + "never_d.vtp";
  const std::string meshes = d + "/sphere_truth.ply " + d + "/sphere_truth.ply " + never;
  expectCleanFailure (runTool (meshes + " -samples -5", PCL_MESH_DISTANCE_TOOL), "-samples", never);
  expectCleanFailure (runTool (meshes + " -repeats 100000", PCL_MESH_DISTANCE_TOOL), "-repeats", never);
  expectCleanFailure (runTool (meshes + " --keep 1.5", PCL_MESH_DISTANCE_TOOL), "-keep", never);
  expectCleanFailure (runTool (meshes + " -space up", PCL_MESH_DISTANCE_TOOL), "-space", never);
  expectCleanFailure (runTool (d + "/sphere.igs.mha " + never + ".ply -threads 100000", kReconstruct), "-threads", never);
  expectCleanFailure (runTool (d + "/sphere.igs.mha " + never + ".ply -iterations 2.5", kReconstruct), "-iterations", never);
  // Slicer's --flag form, a PLY tagged for Slicer.
  const std::string tagged = dir () + "tagged.ply";
  const auto r = runTool (d + "/sphere_truth.ply --largest 1 --o " + tagged + " --space ras", PCL_MESH_TOPOLOGY_TOOL);
  ASSERT_EQ (r.rc, 0) << r.err;
  EXPECT_NE (slurp (tagged).find ("comment SPACE=RAS\n"), std::string::npos);
}

// ---- Reliability: malformed files and impossible values are one-line errors, never crashes or huge allocations ----
namespace
{
/** A binary little-endian PLY: `vertices` points, then faces with the given vertex indices. */
std::string
binaryPly (int vertices, const std::vector<std::array<int, 3>> &faces, int claimed_faces = -1)
{
  std::ostringstream s;
  s << "ply\nformat binary_little_endian 1.0\nelement vertex " << vertices << "\nproperty float x\nproperty float y\n"
    << "property float z\nelement face " << (claimed_faces < 0 ? int (faces.size ()) : claimed_faces)
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (int i = 0; i < vertices; ++i)
  {
    const float v[3] = {float (i), float (i % 2), float (i / 2)};
    s.write (reinterpret_cast<const char *> (v), sizeof v);
  }
  for (const auto &f : faces)
  {
    s.put (char (3));
    s.write (reinterpret_cast<const char *> (f.data ()), 3 * sizeof (int));
  }
  return s.str ();
}
} // namespace

TEST (Reliability, MalformedMeshFilesAreOneLineErrors)
{
  const std::string topo = PCL_MESH_TOPOLOGY_TOOL, out = dir () + "never_topo.json";
  auto check = [&] (const std::string &name, const std::string &content, const std::string &needle) {
    writeText (dir () + name, content);
    expectCleanFailure (runTool (dir () + name + " -json " + out, topo), needle, out);
  };
  const std::string ascii_head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                                 "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
  check ("index.ply", ascii_head + "3 0 1 7\n", "refers to vertex 7");
  check ("index_bin.ply", binaryPly (3, {{0, 1, 9}}), "refers to vertex 9");
  const std::string good = binaryPly (4, {{0, 1, 2}, {1, 2, 3}});
  check ("cut.ply", good.substr (0, good.size () - 7), "truncated");
  check ("claims.ply", binaryPly (4, {{0, 1, 2}}, 1000000000), "truncated");
  check ("words.ply", ascii_head + "3 0 one 2\n", "not a number");
  check ("ascii_cut.ply", ascii_head.substr (0, ascii_head.size () - 6), "truncated");
  std::string stl (80, ' ');
  const std::uint32_t n = 1000;
  stl.append (reinterpret_cast<const char *> (&n), 4);
  stl.append (50 * 3, '\0');
  check ("count.stl", stl, "claims 1000 triangles");
  check ("huge.vtk", "# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0 0 0 1 0\n"
                     "POLYGONS 1000000000 4000000000\n3 0 1 2\n",
         "POLYGONS");
  check ("nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "'nan' is not a finite number");
  check ("face.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "refers to vertex 4");
  // The same file through the simulator's mesh phantom.
  expectCleanFailure (runTool (dir () + "simbad -phantom " + dir () + "index.ply", kSimulate), "refers to vertex 7",
                      dir () + "simbad/index.ply.igs.mha");
  // A well-formed file still reads.
  writeText (dir () + "good.ply", good);
  EXPECT_EQ (runTool (dir () + "good.ply", topo).rc, 0);
  writeText (dir () + "good.obj", "# a tetrahedron\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\n"
                                  "f 1//1 3//1 2//1\nf 1//1 2//1 4//1\nf 2//1 3//1 4//1\nf -4//1 -1//1 -2//1\n");
  const auto tet = runTool (dir () + "good.obj", topo);
  EXPECT_EQ (tet.rc, 0) << tet.err;
  EXPECT_NE (tet.out.find (" 4      1 "), std::string::npos) << tet.out;  // 4 faces, 1 component: none dropped
  // Faces in two index forms: VTK's reader loaded 2 of these 4; refused.
  check ("mixed.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvn 0 0 1\nf 1 3 2\nf 1/1/1 2/1/1 4/1/1\nf 1 4 3\n"
                      "f 2/1/1 3/1/1 4/1/1\n",
         "faces mix the index forms v and v/t/n");
}

TEST (Reliability, HeadersThatClaimTooMuchAndDegenerateInput)
{
  const std::string out = dir () + "never_rel.ply";
  // A PCD claiming a billion points, a field file claiming a 100000-wide network: refused before allocating.
  writeText (dir () + "billion.pcd", "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000000000\nHEIGHT 1\n"
                                     "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1000000000\nDATA binary\n0123456789");
  expectCleanFailure (runTool (dir () + "billion.pcd " + out + kSmall), "claims", out);
  writeText (dir () + "wide.nsdf", "PCL_NEURAL_SDF_FIELD 1\ntype mlp\nhidden_layers 8\nhidden_width 100000\nskip_layer 4\n"
                                   "weight_norm 1\ncentre_x 0\ncentre_y 0\ncentre_z 0\nscale 1\nbox_min_x -1\nbox_min_y -1\n"
                                   "box_min_z -1\nbox_max_x 1\nbox_max_y 1\nbox_max_z 1\nnum_tensors 20\nend_header\n");
  expectCleanFailure (runTool ("-load_model " + dir () + "wide.nsdf " + out), "wide.nsdf", out);
  writeText (dir () + "text.nsdf", "PCL_NEURAL_SDF_FIELD 1\ntype mlp\nhidden_layers 2\nhidden_width 8x\nskip_layer 1\n"
                                   "weight_norm 1\ncentre_x 0\ncentre_y 0\ncentre_z 0\nscale 1\nbox_min_x -1\nbox_min_y -1\n"
                                   "box_min_z -1\nbox_max_x 1\nbox_max_y 1\nbox_max_z 1\nnum_tensors 20\nend_header\n" +
                                   std::string (4096, '\0'));
  expectCleanFailure (runTool ("-load_model " + dir () + "text.nsdf " + out), "hidden_width '8x'", out);
  // An existing directory as the output is refused before any work.
  ::mkdir ((dir () + "adir.ply").c_str (), 0755);
  const auto r = runTool (torusFile () + " " + dir () + "adir.ply" + kSmall);
  EXPECT_NE (r.rc, 0);
  EXPECT_NE (r.err.find ("is a directory"), std::string::npos) << r.err;
  // XML nested 50 000 deep (the recursive parser would overflow the stack), and a directory given as -config.
  const std::string d = simulatedSphere ();
  {
    std::string deep;
    for (int i = 0; i < 50000; ++i)
      deep += "<a>";
    writeText (dir () + "deep.xml", deep);
  }
  expectCleanFailure (runTool (d + "/sphere.igs.mha -config " + dir () + "deep.xml " + out + " -method iso", kReconstruct),
                      "nested deeper", out);
  expectCleanFailure (runTool (d + "/sphere.igs.mha -config " + dir () + " " + out + " -method iso", kReconstruct),
                      "not a regular file", out);
  // A plane calibration whose ReferenceToTracker is singular: an error naming the line, not a Ceres abort.
  {
    std::ostringstream csv;
    csv << "frame,u,v,p00,p01,p02,p03,p10,p11,p12,p13,p20,p21,p22,p23,p30,p31,p32,p33,r00,r01,r02,r03,r10,r11,r12,r13,r20,"
           "r21,r22,r23,r30,r31,r32,r33\n";
    for (int i = 0; i < 8; ++i)
      csv << i << "," << 10 * i << ",20,1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,1\n";
    writeText (dir () + "singular.csv", csv.str ());
  }
  const std::string cal = dir () + "never_cal.xml";
  expectCleanFailure (runTool ("-mode plane -points " + dir () + "singular.csv -init " + d + "/sphere_config.xml -o " + cal, kCalibrate),
                      "not a rigid transform", cal);
  // Values no run can use.
  expectCleanFailure (runTool (dir () + "simdrop -phantom sphere -drop 1", kSimulate), "-drop", dir () + "simdrop/sphere.igs.mha");
  expectCleanFailure (runTool (d + "/sphere_truth.ply -radii 1e9", PCL_MESH_CURVATURE_TOOL), "-radii", out);
  expectCleanFailure (runTool (torusFile () + " " + out + kSmall + " -threads 100000"), "-threads", out);
}

TEST (Reliability, AFailedRunLeavesSideOutputsAsTheyWere)
{
  const std::string d = simulatedSphere ();
  const std::string cloud = dir () + "kept.pcd", volume = dir () + "kept.vti", out = dir () + "never_side.ply";
  writeText (cloud, "precious");
  writeText (volume, "precious");
  // Fails after the voxels are made (no CUDA here, or no such GPU): -save_cloud and -save_volume must stay as they were.
  const auto r = runTool (d + "/sphere.igs.mha -config " + d + "/sphere_config.xml " + out + " -device cuda:7 -save_cloud " + cloud +
                              " -save_volume " + volume,
                          kReconstruct);
  EXPECT_NE (r.rc, 0);
  EXPECT_FALSE (exists (out));
  EXPECT_EQ (slurp (cloud), "precious");
  EXPECT_EQ (slurp (volume), "precious");
}
