#include <pcl_neural_sdf/simulation/sweep_simulator.h>
#include <pcl_neural_sdf/freehand/mask_to_points.h>
#include <pcl_neural_sdf/mesh/triangle_mesh.h>

#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
using V = Eigen::Vector3d;

Eigen::Matrix4d
rigid (const Eigen::Matrix3d &r, const V &t)
{
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity ();
  m.topLeftCorner<3, 3> () = r;
  m.topRightCorner<3, 1> () = t;
  return m;
}

/** A random rigid perturbation: rotation by N(0, deg) about a random axis, translation N(0, mm) per axis. */
Eigen::Matrix4d
randomPerturbation (std::mt19937_64 &rng, double mm, double deg)
{
  std::normal_distribution<double> n (0.0, 1.0);
  V axis (n (rng), n (rng), n (rng));
  if (axis.norm () < 1e-12)
    axis = V::UnitZ ();
  const double angle = deg * M_PI / 180.0 * n (rng);
  const V t (mm * n (rng), mm * n (rng), mm * n (rng));
  return rigid (Eigen::AngleAxisd (angle, axis.normalized ()).toRotationMatrix (), t);
}

/** Smooth band-limited noise: a few plane waves of the given wavelength with random directions and phases. */
struct SmoothNoise
{
  std::vector<V> k;
  std::vector<double> phase;
  double amplitude = 0;
  SmoothNoise (std::mt19937_64 &rng, double amp, double wavelength) : amplitude (amp)
  {
    std::normal_distribution<double> n (0.0, 1.0);
    std::uniform_real_distribution<double> u (0.0, 2 * M_PI);
    for (int i = 0; i < 6; ++i)
    {
      V d (n (rng), n (rng), n (rng));
      k.push_back (d.normalized () * (2 * M_PI / std::max (1e-6, wavelength)));
      phase.push_back (u (rng));
    }
  }
  double operator() (const V &p) const
  {
    if (amplitude == 0)
      return 0;
    double s = 0;
    for (std::size_t i = 0; i < k.size (); ++i)
      s += std::sin (k[i].dot (p) + phase[i]);
    return amplitude * s / std::sqrt (0.5 * k.size ());  // unit variance before scaling
  }
  /** The largest |value| it can take: every wave at its crest. */
  double bound () const { return amplitude * double (k.size ()) / std::sqrt (0.5 * k.size ()); }
};

/** The view transform (sweep frame → tracker, a rotation about the phantom box's centre) and the phantom's box in
  * the sweep frame, where the probe travels along x and looks down −z. Identity for azimuth = roll = 0. */
struct SweepFrame
{
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity ();
  V lo, hi;
};

SweepFrame
sweepFrame (const Phantom &phantom, const SweepSettings &s)
{
  SweepFrame f;
  const V lo = phantom.boxMin () + s.phantom_offset_mm, hi = phantom.boxMax () + s.phantom_offset_mm;
  f.lo = lo;
  f.hi = hi;
  if (s.azimuth_deg == 0 && s.roll_deg == 0)
    return f;
  const Eigen::Matrix3d r = Eigen::AngleAxisd (s.azimuth_deg * M_PI / 180.0, V::UnitZ ()).toRotationMatrix () *
                            Eigen::AngleAxisd (s.roll_deg * M_PI / 180.0, V::UnitX ()).toRotationMatrix ();
  const V c = 0.5 * (lo + hi);
  f.view = rigid (r, c - r * c);
  const Eigen::Matrix4d inv = f.view.inverse ();
  f.lo = V::Constant (1e300);
  f.hi = V::Constant (-1e300);
  for (int k = 0; k < 8; ++k)
  {
    const V corner ((k & 1) ? hi.x () : lo.x (), (k & 2) ? hi.y () : lo.y (), (k & 4) ? hi.z () : lo.z ());
    const V q = (inv * corner.homogeneous ()).head<3> ();
    f.lo = f.lo.cwiseMin (q);
    f.hi = f.hi.cwiseMax (q);
  }
  return f;
}

/** The image size that fits the phantom in this sweep's view (plus margins). */
Eigen::Vector2i
fittedImageSize (const SweepFrame &f, const SweepSettings &s)
{
  return {int (std::ceil ((f.hi.y () - f.lo.y () + 20.0) / s.pixel_spacing_mm)),
          int (std::ceil ((f.hi.z () - f.lo.z () + s.standoff_mm + 10.0) / s.pixel_spacing_mm))};
}

void
disc (std::vector<std::uint8_t> &px, int w, int h, int cx, int cy, double r, std::uint8_t value)
{
  const int ir = int (std::ceil (r));
  for (int y = std::max (0, cy - ir); y <= std::min (h - 1, cy + ir); ++y)
    for (int x = std::max (0, cx - ir); x <= std::min (w - 1, cx + ir); ++x)
      if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r)
        px[std::size_t (y) * w + x] = value;
}

/** The phantom (moved by `offset`) cut by the image plane: 1 where its SDF plus the boundary jitter is negative.
  * Pixels mapping outside the phantom's box (`lo`, `hi`, moved) plus 2 mm are skipped. Blocks of `block` × `block`
  * pixels, split in four until decided: a block whose centre's SDF exceeds the block's radius, the jitter's bound and
  * twice the value's tolerance (Phantom::sdfWithTolerance) is decided by that one value — the same pixels as
  * evaluating each (the SDF is within the tolerance of a 1-Lipschitz function), and only pixels within about the
  * jitter's bound of the surface are evaluated one by one: a 240 mm mesh phantom's far field is 2.5 mm coarse, so a
  * fixed block of 8 evaluated every pixel within ~13 mm of its surface, one exact mesh query each. */
std::vector<std::uint8_t>
phantomMask (const Phantom &phantom, const Eigen::Matrix4d &image_to_tracker, int W, int H, const V &lo, const V &hi,
             const V &offset, const SmoothNoise &jitter, int block)
{
  std::vector<std::uint8_t> pixels (std::size_t (W) * H, 0);
  const auto in_box = [&] (const V &p) { return !(p.array () < lo.array () - 2.0).any () && !(p.array () > hi.array () + 2.0).any (); };
  const auto pixel = [&] (int x, int y) {
    const V p = imageToFrame (image_to_tracker, Eigen::Vector2d (x, y));
    if (in_box (p) && phantom.sdf (p - offset) + jitter (p) < 0)
      pixels[std::size_t (y) * W + x] = 1;
  };
  if (block <= 1 || !std::isfinite (phantom.sdfTolerance ()))
  {
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        pixel (x, y);
    return pixels;
  }
  const double jitter_bound = jitter.bound ();
  std::vector<std::array<int, 4>> blocks;  // x0, y0, x1, y1 (inclusive)
  for (int y0 = 0; y0 < H; y0 += block)
    for (int x0 = 0; x0 < W; x0 += block)
      blocks.push_back ({x0, y0, std::min (W, x0 + block) - 1, std::min (H, y0 + block) - 1});
  while (!blocks.empty ())
  {
    const auto [x0, y0, x1, y1] = blocks.back ();
    blocks.pop_back ();
    if (x0 == x1 && y0 == y1)
    {
      pixel (x0, y0);
      continue;
    }
    const V c = imageToFrame (image_to_tracker, Eigen::Vector2d (0.5 * (x0 + x1), 0.5 * (y0 + y1)));
    double radius = 0;  // the image maps affinely: every pixel lies within the farthest corner's distance
    for (const auto &corner : {Eigen::Vector2d (x0, y0), Eigen::Vector2d (x1, y0), Eigen::Vector2d (x0, y1), Eigen::Vector2d (x1, y1)})
      radius = std::max (radius, (imageToFrame (image_to_tracker, corner) - c).norm ());
    // A block wholly outside the box plus 2 mm has no pixel to set.
    const V reach = V::Constant (radius + 2.0);
    if ((c.array () < lo.array () - reach.array ()).any () || (c.array () > hi.array () + reach.array ()).any ())
      continue;
    double tolerance = 0;
    const double d = phantom.sdfWithTolerance (c - offset, tolerance);
    if (std::fabs (d) > radius + jitter_bound + 2 * tolerance + 1e-9)
    {
      if (d < 0)  // wholly inside: every pixel of the block in the box is 1
        for (int y = y0; y <= y1; ++y)
          for (int x = x0; x <= x1; ++x)
            pixels[std::size_t (y) * W + x] = in_box (imageToFrame (image_to_tracker, Eigen::Vector2d (x, y)));
      continue;
    }
    const int xm = (x0 + x1) / 2, ym = (y0 + y1) / 2;  // halves; a one-pixel-wide side stays whole
    for (const auto &xs : {std::array<int, 2>{x0, xm}, std::array<int, 2>{xm + 1, x1}})
      for (const auto &ys : {std::array<int, 2>{y0, ym}, std::array<int, 2>{ym + 1, y1}})
        if (xs[0] <= xs[1] && ys[0] <= ys[1])
          blocks.push_back ({xs[0], ys[0], xs[1], ys[1]});
  }
  return pixels;
}

/** An acoustic shadow: in each column, mask pixels deeper than `depth_mm` below the first one are lost. */
void
castShadow (std::vector<std::uint8_t> &pixels, int W, int H, double spacing_mm, double depth_mm)
{
  for (int x = 0; x < W; ++x)
  {
    int first = -1;
    for (int y = 0; y < H; ++y)
    {
      auto &v = pixels[std::size_t (y) * W + x];
      if (v && first < 0)
        first = y;
      if (first >= 0 && (y - first) * spacing_mm > depth_mm)
        v = 0;
    }
  }
}

/** `holes` dropout discs (radius in pixels) cleared around random mask pixels, then `specks` false-positive discs set
  * at random background pixels. */
void
addDropoutAndSpeckle (std::vector<std::uint8_t> &pixels, int W, int H, int holes, int specks, double hole_r,
                      double speck_r, std::mt19937_64 &rng)
{
  std::uniform_real_distribution<double> uni (0.0, 1.0);
  std::vector<std::pair<int, int>> inside;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (pixels[std::size_t (y) * W + x])
        inside.emplace_back (x, y);
  for (int i = 0; i < holes && !inside.empty (); ++i)
  {
    const auto &cxy = inside[std::size_t (uni (rng) * inside.size ()) % inside.size ()];
    disc (pixels, W, H, cxy.first, cxy.second, hole_r, 0);
  }
  for (int i = 0; i < specks; ++i)
  {
    const int x = int (uni (rng) * W), y = int (uni (rng) * H);
    if (!pixels[std::size_t (y) * W + x])
      disc (pixels, W, H, x, y, speck_r, 1);
  }
}

/** `mesh` moved by `offset` (mm). */
pcl::PolygonMesh
translatedMesh (const pcl::PolygonMesh &mesh, const V &offset)
{
  TriangleMesh moved = TriangleMesh::fromPolygonMesh (mesh);
  for (auto &p : moved.vertices)
  {
    p.x += float (offset.x ());
    p.y += float (offset.y ());
    p.z += float (offset.z ());
  }
  return moved.toPolygonMesh (mesh.header);
}
} // namespace

SweepCorruption
SweepCorruption::preset (const std::string &name)
{
  SweepCorruption c;
  if (name == "default")
    return c;
  if (name == "none")
  {
    c.boundary_jitter_mm = c.dropout_holes_per_frame = c.speckle_per_frame = c.shadow_depth_mm = 0;
    c.dropped_frame_probability = c.tracking_noise_mm = c.tracking_noise_deg = 0;
    return c;
  }
  if (name == "mild")
  {
    c.boundary_jitter_mm = 0.15;
    c.dropout_holes_per_frame = 0.1;
    c.speckle_per_frame = 0.3;
    c.dropped_frame_probability = 0.01;
    c.tracking_noise_mm = 0.3;
    c.tracking_noise_deg = 0.15;
    return c;
  }
  throw std::invalid_argument ("unknown corruption preset '" + name + "' (none, mild, default)");
}

SimulatedSweep
simulateSweep (const Phantom &phantom, const SweepSettings &s)
{
  if (!(s.pixel_spacing_mm > 0) || !(s.frame_spacing_mm > 0) || s.standoff_mm < 0 || s.frame_rate_hz <= 0)
    throw std::invalid_argument ("sweep settings: spacings and frame rate must be > 0, standoff >= 0");
  const SweepCorruption &c = s.corruption;
  std::mt19937_64 rng (s.seed);
  std::uniform_real_distribution<double> uni (0.0, 1.0);

  const V lo = phantom.boxMin () + s.phantom_offset_mm, hi = phantom.boxMax () + s.phantom_offset_mm;
  const SweepFrame view = sweepFrame (phantom, s);
  const V &slo = view.lo, &shi = view.hi;  // the box where the path is planned
  const double sp = s.pixel_spacing_mm;
  const Eigen::Vector2i fitted = fittedImageSize (view, s);
  const int W = s.image_width > 0 ? s.image_width : fitted.x ();
  const int H = s.image_height > 0 ? s.image_height : fitted.y ();
  if (W < 2 || H < 2)
    throw std::invalid_argument ("sweep settings: image must be at least 2x2 pixels");

  SimulatedSweep out;
  // Image → probe: column x → lateral X (centred), row y → depth Z; the third column keeps it right-handed.
  Eigen::Matrix4d mc = Eigen::Matrix4d::Zero ();
  mc (0, 0) = sp;
  mc (0, 3) = -0.5 * W * sp;
  mc (1, 2) = -1.0;
  mc (2, 1) = sp;
  mc (3, 3) = 1.0;
  out.image_to_probe_true = mc;
  out.image_to_probe_reported = randomPerturbation (rng, c.calibration_error_mm, c.calibration_error_deg) * mc;

  // Probe axes in the tracker frame: X = world y, Y (sweep) = world x, Z (depth) = world −z.
  Eigen::Matrix3d r0;
  r0.col (0) = V::UnitY ();
  r0.col (1) = V::UnitX ();
  r0.col (2) = -V::UnitZ ();
  const double x0 = slo.x () - 2.0, x1 = shi.x () + 2.0;
  const int frames = std::max (2, int (std::floor ((x1 - x0) / s.frame_spacing_mm)) + 1);
  // Tremor and tilt: slow sinusoids with random phases along the sweep.
  double ph[6];
  for (double &p : ph)
    p = 2 * M_PI * uni (rng);
  const SmoothNoise jitter (rng, c.boundary_jitter_mm, c.boundary_jitter_scale_mm);
  // The drift field has its own stream, so a sweep without drift draws what it drew before it existed.
  std::mt19937_64 drift_rng (c.tracking_drift_seed != 0 ? c.tracking_drift_seed : s.seed ^ 0x5eed0fd71f7ULL);
  std::vector<SmoothNoise> drift;
  if (c.tracking_drift_mm > 0 || c.tracking_drift_deg > 0)
    for (int k = 0; k < 6; ++k)
      drift.emplace_back (drift_rng, k < 3 ? c.tracking_drift_mm : c.tracking_drift_deg * M_PI / 180.0,
                          c.tracking_drift_scale_mm);
  std::poisson_distribution<int> holes (std::max (0.0, c.dropout_holes_per_frame)),
      specks (std::max (0.0, c.speckle_per_frame));

  TrackedSequence &seq = out.sequence;
  seq.width = W;
  seq.height = H;
  seq.orientation = "MF";
  seq.fields["SimulatedPhantom"] = phantom.name ();
  const double hole_r = c.dropout_radius_mm / sp, speck_r = c.speckle_radius_mm / sp;
  // The probe's path: position along the sweep u ∈ [0, 1] → ProbeToTracker (tremor and tilt: slow sinusoids).
  auto pathPose = [&] (double u) {
    const double lateral = s.tremor_mm * (std::sin (2 * M_PI * 1.3 * u + ph[0]) + 0.5 * std::sin (2 * M_PI * 4.1 * u + ph[1]));
    const double vertical = s.tremor_mm * 0.5 * (std::sin (2 * M_PI * 2.2 * u + ph[2]) + std::sin (2 * M_PI * 5.3 * u + ph[3]));
    const double tilt_x = s.tilt_deg * M_PI / 180.0 * std::sin (2 * M_PI * 0.8 * u + ph[4]);
    const double tilt_z = s.tilt_deg * M_PI / 180.0 * std::sin (2 * M_PI * 1.1 * u + ph[5]);
    const Eigen::Matrix3d r = r0 * Eigen::AngleAxisd (tilt_x, V::UnitX ()).toRotationMatrix () *
                              Eigen::AngleAxisd (tilt_z, V::UnitZ ()).toRotationMatrix ();
    const V ts (x0 + u * (x1 - x0), 0.5 * (slo.y () + shi.y ()) + lateral, shi.z () + s.standoff_mm + vertical);
    return Eigen::Matrix4d (view.view * rigid (r, ts));
  };
  // The tracker's latency: a frame's reported pose is where the probe was that much earlier.
  const double latency_u = c.tracking_latency_s * s.frame_rate_hz / (frames - 1);
  for (int f = 0; f < frames; ++f)
  {
    const double u = double (f) / (frames - 1);
    const Eigen::Matrix4d p2t = pathPose (u);
    const Eigen::Matrix4d reported = c.tracking_latency_s != 0 ? pathPose (u - latency_u) : p2t;
    const Eigen::Matrix3d rw = reported.topLeftCorner<3, 3> ();
    const V t = reported.topRightCorner<3, 1> ();
    // Draw every random number of the frame before deciding to drop it, so dropping keeps the others' streams.
    const bool dropped = uni (rng) < c.dropped_frame_probability;
    const Eigen::Matrix4d noise = randomPerturbation (rng, c.tracking_noise_mm, c.tracking_noise_deg);

    TrackedFrame fr;
    fr.pixels = phantomMask (phantom, p2t * mc, W, H, lo, hi, s.phantom_offset_mm, jitter, s.mask_block);
    if (c.shadow_depth_mm > 0)
      castShadow (fr.pixels, W, H, sp, c.shadow_depth_mm);
    const int nh = holes (rng), ns = specks (rng);
    addDropoutAndSpeckle (fr.pixels, W, H, nh, ns, hole_r, speck_r, rng);
    if (dropped)
    {
      ++out.dropped_frames;
      continue;
    }
    Eigen::Matrix3d rd = Eigen::Matrix3d::Identity ();
    V td = V::Zero ();
    if (!drift.empty ())
    {
      const V at = p2t.topRightCorner<3, 1> ();
      const V aa (drift[3](at), drift[4](at), drift[5](at));
      td = V (drift[0](at), drift[1](at), drift[2](at));
      if (aa.norm () > 0)
        rd = Eigen::AngleAxisd (aa.norm (), aa.normalized ()).toRotationMatrix ();
    }
    fr.transforms["ProbeToTracker"] = rigid (rd * noise.topLeftCorner<3, 3> () * rw, t + noise.topRightCorner<3, 1> () + td);
    fr.transform_ok["ProbeToTracker"] = true;
    fr.transforms["TrueProbeToTracker"] = p2t;
    fr.transform_ok["TrueProbeToTracker"] = true;
    fr.transforms["ReferenceToTracker"] = Eigen::Matrix4d::Identity ();
    fr.transform_ok["ReferenceToTracker"] = true;
    fr.timestamp = f / s.frame_rate_hz;
    seq.frames.push_back (std::move (fr));
    out.probe_to_tracker_true.push_back (p2t);
  }

  out.ground_truth = translatedMesh (phantom.groundTruthMesh (0.25), s.phantom_offset_mm);
  if (out.sequence.frames.empty ())
    throw std::invalid_argument ("sweep simulation: every frame was dropped (dropped-frame probability " +
                                 std::to_string (s.corruption.dropped_frame_probability) + ")");
  return out;
}

SimulatedSweep
simulateSweeps (const Phantom &phantom, const std::vector<SweepSettings> &sweeps)
{
  if (sweeps.empty ())
    throw std::invalid_argument ("sweep settings: no sweeps");
  std::vector<SweepSettings> ss = sweeps;
  Eigen::Vector2i size (0, 0);  // one probe: one image size for every view
  for (const auto &s : ss)
  {
    if (!(s.pixel_spacing_mm > 0) || s.pixel_spacing_mm != ss[0].pixel_spacing_mm)
      throw std::invalid_argument ("sweep settings: one probe, one pixel spacing (> 0) for all sweeps");
    const Eigen::Vector2i f = fittedImageSize (sweepFrame (phantom, s), s);
    size = size.cwiseMax (Eigen::Vector2i (s.image_width > 0 ? s.image_width : f.x (), s.image_height > 0 ? s.image_height : f.y ()));
  }
  SimulatedSweep out;
  for (std::size_t k = 0; k < ss.size (); ++k)
  {
    if (ss[k].corruption.tracking_drift_seed == 0)  // one tracker, one field distortion for every view
      ss[k].corruption.tracking_drift_seed = ss[0].seed ^ 0x5eed0fd71f7ULL;
    ss[k].image_width = size.x ();
    ss[k].image_height = size.y ();
    SimulatedSweep one = simulateSweep (phantom, ss[k]);
    if (k == 0)
    {
      out = std::move (one);
      continue;
    }
    const double t0 = out.sequence.frames.empty () ? 0.0 : out.sequence.frames.back ().timestamp + 1.0;
    for (auto &f : one.sequence.frames)
    {
      f.timestamp += t0;
      out.sequence.frames.push_back (std::move (f));
    }
    out.probe_to_tracker_true.insert (out.probe_to_tracker_true.end (), one.probe_to_tracker_true.begin (),
                                      one.probe_to_tracker_true.end ());
    out.dropped_frames += one.dropped_frames;
  }
  return out;
}

} // namespace pcl_neural_sdf
