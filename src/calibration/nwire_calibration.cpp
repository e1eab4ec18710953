#include <pcl_neural_sdf/calibration/nwire_calibration.h>
#include <pcl_neural_sdf/freehand/tracked_sequence.h>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "calibration/calibration_solver.h"
#include "freehand/xml_file.h"

#include <boost/property_tree/ptree.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
namespace pt = boost::property_tree;

[[noreturn]] void
fail (const std::string &path, const std::string &what)
{
  throw std::runtime_error (path + ": " + what);
}

template <int N>
Eigen::Matrix<double, N, 1>
parseNumbers (const std::string &text, const std::string &path, const std::string &what)
{
  std::istringstream s (text);
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i)
    if (!(s >> v[i]) || !std::isfinite (v[i]))
      fail (path, what + ": expected " + std::to_string (N) + " finite numbers, got '" + text + "'");
  return v;
}


/** Phantom → Probe for one frame: ProbeToTracker⁻¹ · ReferenceToTracker · PhantomToReference. */
Eigen::Matrix4d
phantomToProbe (const NWireData &data, const NWireFrame &f)
{
  return f.probe_to_tracker.inverse () * f.reference_to_tracker * data.phantom_to_reference;
}

struct MiddlePoint
{
  Eigen::Vector2d pixel;
  Eigen::Vector3d probe;  ///< the wire point in the Probe frame
};

std::vector<MiddlePoint>
middlePoints (const NWireData &data, const std::vector<NWireFrame> &frames)
{
  std::vector<MiddlePoint> out;
  for (const auto &f : frames)
  {
    const Eigen::Matrix4d to_probe = phantomToProbe (data, f);
    for (std::size_t p = 0; p < data.patterns.size (); ++p)
    {
      const auto &a = f.dots[3 * p], &b = f.dots[3 * p + 1], &c = f.dots[3 * p + 2];
      const Eigen::Vector3d w = middleWirePoint (data.patterns[p], a, b, c);
      out.push_back ({b, (to_probe * w.homogeneous ()).head<3> ()});
    }
  }
  return out;
}

/** The 3D middle-wire residual of SPEC §7, in the Probe frame. */
struct MiddleWireResidual
{
  Eigen::Vector2d pixel;
  Eigen::Vector3d probe;
  template <typename T>
  bool operator() (const T *angle_axis, const T *translation, const T *scale, T *r) const
  {
    // scale = (sx, sy, shear)
    const T p[3] = {T (pixel.x ()) * scale[0] + T (pixel.y ()) * scale[2], T (pixel.y ()) * scale[1], T (0)};
    T q[3];
    ceres::AngleAxisRotatePoint (angle_axis, p, q);
    for (int k = 0; k < 3; ++k)
      r[k] = q[k] + translation[k] - T (probe[k]);
    return true;
  }
};

double
trimmedMean (std::vector<double> e, double keep)
{
  if (e.empty ())
    return 0;
  std::sort (e.begin (), e.end ());
  const std::size_t n = std::max<std::size_t> (1, std::size_t (std::floor (keep * e.size () + 0.5)));
  double s = 0;
  for (std::size_t i = 0; i < n; ++i)
    s += e[i];
  return s / n;
}
} // namespace

Eigen::Matrix4d
ImageToProbeParameters::matrix () const
{
  const double angle = angle_axis.norm ();
  const Eigen::Matrix3d R =
      angle > 0 ? Eigen::AngleAxisd (angle, angle_axis / angle).toRotationMatrix () : Eigen::Matrix3d::Identity ();
  Eigen::Matrix3d K = Eigen::Vector3d (scale[0], scale[1], 0.5 * (scale[0] + scale[1])).asDiagonal ();
  K (0, 1) = shear;
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity ();
  m.block<3, 3> (0, 0) = R * K;
  m.block<3, 1> (0, 3) = translation;
  return m;
}

double
imageCornerDistance (const Eigen::Matrix4d &a, const Eigen::Matrix4d &b, double u_max, double v_max)
{
  double worst = 0;
  for (double u : {0.0, u_max})
    for (double v : {0.0, v_max})
      worst = std::max (worst, ((a - b) * Eigen::Vector4d (u, v, 0, 1)).head<3> ().norm ());
  return worst;
}

ImageToProbeParameters
ImageToProbeParameters::fromMatrix (const Eigen::Matrix4d &m, bool with_shear)
{
  ImageToProbeParameters p;
  const Eigen::Vector3d c0 = m.block<3, 1> (0, 0);
  Eigen::Vector3d c1 = m.block<3, 1> (0, 1);
  if (with_shear && c0.norm () > 0)
  {
    p.shear = c1.dot (c0.normalized ());
    c1 -= p.shear * c0.normalized ();
  }
  p.scale = Eigen::Vector2d (c0.norm (), c1.norm ());
  if (!(p.scale.minCoeff () > 0))
    throw std::invalid_argument ("ImageToProbe: a zero pixel scale (degenerate matrix)");
  Eigen::Matrix3d A;
  A.col (0) = c0 / p.scale[0];
  A.col (1) = c1 / p.scale[1];
  A.col (2) = A.col (0).cross (A.col (1));
  Eigen::JacobiSVD<Eigen::Matrix3d> svd (A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU () * svd.matrixV ().transpose ();
  if (R.determinant () < 0)
  {
    Eigen::Matrix3d U = svd.matrixU ();
    U.col (2) *= -1;
    R = U * svd.matrixV ().transpose ();
  }
  const Eigen::AngleAxisd aa (R);
  p.angle_axis = aa.axis () * aa.angle ();
  p.translation = m.block<3, 1> (0, 3);
  return p;
}

Eigen::Vector3d
middleWirePoint (const NWirePattern &pattern, const Eigen::Vector2d &a, const Eigen::Vector2d &b, const Eigen::Vector2d &c)
{
  const auto &w0 = pattern.wires[0], &w1 = pattern.wires[1], &w2 = pattern.wires[2];
  const double ac = (a - c).norm ();
  if (!(ac > 0))
    throw std::invalid_argument ("N-wire: the two parallel wires' dots coincide");
  const double r = (a - b).norm () / ac;
  // The axis across the parallel wires, in the pattern's plane.
  const Eigen::Vector3d d0 = (w0.back - w0.front).normalized ();
  Eigen::Vector3d across = (w2.front - w0.front);
  across -= across.dot (d0) * d0;
  const double spacing = across.norm ();
  across /= spacing;
  const Eigen::Vector3d diag = w1.back - w1.front;
  const double slope = diag.dot (across);
  if (!(std::fabs (slope) > 1e-9 * diag.norm ()))
    throw std::invalid_argument ("N-wire: the middle wire " + w1.name + " is parallel to the others");
  const double t = (r * spacing - (w1.front - w0.front).dot (across)) / slope;
  return w1.front + t * diag;
}

NWireData
readFcalNWireData (const std::string &results_xml, const std::string &config_xml)
{
  NWireData data;
  // ---- the phantom (config) ----
  const pt::ptree config = detail::readXmlFile (config_xml);
  const auto geometry = config.get_child_optional ("PlusConfiguration.PhantomDefinition.Geometry");
  if (!geometry)
    fail (config_xml, "no <PhantomDefinition><Geometry> (an fCal device-set config is needed)");
  std::map<std::string, std::pair<std::size_t, int>> wire_slot;  // name → (pattern, wire)
  for (const auto &g : *geometry)
  {
    if (g.first != "Pattern" || g.second.get<std::string> ("<xmlattr>.Type", "") != "NWire")
      continue;
    NWirePattern pattern;
    int k = 0;
    for (const auto &w : g.second)
    {
      if (w.first != "Wire")
        continue;
      if (k == 3)
        fail (config_xml, "an NWire pattern with more than 3 wires");
      NWire &wire = pattern.wires[k];
      wire.name = w.second.get<std::string> ("<xmlattr>.Name", "");
      wire.front = parseNumbers<3> (w.second.get<std::string> ("<xmlattr>.EndPointFront", ""), config_xml, "wire " + wire.name + " EndPointFront");
      wire.back = parseNumbers<3> (w.second.get<std::string> ("<xmlattr>.EndPointBack", ""), config_xml, "wire " + wire.name + " EndPointBack");
      if (!((wire.back - wire.front).norm () > 0))
        fail (config_xml, "wire " + wire.name + " has equal end points");
      wire_slot[wire.name] = {data.patterns.size (), k};
      ++k;
    }
    if (k != 3)
      fail (config_xml, "an NWire pattern needs 3 wires, found " + std::to_string (k));
    data.patterns.push_back (pattern);
  }
  if (data.patterns.empty ())
    fail (config_xml, "no <Pattern Type=\"NWire\"> in <PhantomDefinition><Geometry>");
  data.phantom_to_reference = readConfigTransform (config_xml, "Phantom", "Reference");

  // ---- the segmented frames (results) ----
  const pt::ptree results = detail::readXmlFile (results_xml);
  const auto root = results.get_child_optional ("ProbeCalibrationResult");
  if (!root)
    fail (results_xml, "not an fCal results file (no <ProbeCalibrationResult>)");
  if (const auto tr = root->get_child_optional ("CalibrationResults.Transform"))
    data.plus_image_to_probe = parsePlusMatrix (tr->get<std::string> ("<xmlattr>.Matrix", ""), results_xml, "ImageToProbe");
  if (const auto st = root->get_child_optional ("ErrorReport.ReprojectionError3DStatistics.<xmlattr>"))
  {
    data.plus_calibration_mean_mm = st->get<double> ("CalibrationMeanMm", -1);
    data.plus_validation_mean_mm = st->get<double> ("ValidationMeanMm", -1);
  }
  const std::size_t ndots = 3 * data.patterns.size ();
  auto readFrames = [&] (const char *section, std::vector<NWireFrame> &out) {
    const auto sec = root->get_child_optional (std::string ("ErrorReport.") + section);
    if (!sec)
      return;
    for (const auto &fr : *sec)
    {
      if (fr.first != "Frame" || fr.second.get<std::string> ("<xmlattr>.SegmentationStatus", "OK") != "OK")
        continue;
      NWireFrame f;
      f.dots.assign (ndots, Eigen::Vector2d::Constant (std::nan ("")));
      std::size_t found = 0;
      if (const auto pts = fr.second.get_child_optional ("SegmentedPoints"))
        for (const auto &p : *pts)
        {
          if (p.first != "Point")
            continue;
          const auto it = wire_slot.find (p.second.get<std::string> ("<xmlattr>.WireName", ""));
          if (it == wire_slot.end ())
            continue;
          const Eigen::Vector3d uvw = parseNumbers<3> (p.second.get<std::string> ("<xmlattr>.Position", ""), results_xml,
                                                       std::string (section) + " point position");
          f.dots[3 * it->second.first + it->second.second] = uvw.head<2> ();
          ++found;
        }
      bool probe_ok = false, reference_ok = false;
      const auto tf = fr.second.get_child_optional ("TrackedFrame");
      if (tf && data.image_size.x () == 0)
      {
        std::istringstream fs (tf->get<std::string> ("<xmlattr>.FrameSize", ""));
        fs >> data.image_size.x () >> data.image_size.y ();
      }
      if (tf)
        for (const auto &c : *tf)
        {
          if (c.first != "CustomFrameField")
            continue;
          const std::string name = c.second.get<std::string> ("<xmlattr>.Name", ""),
                            value = c.second.get<std::string> ("<xmlattr>.Value", "");
          if (name == "ProbeToTrackerTransform")
            f.probe_to_tracker = parsePlusMatrix (value, results_xml, name), probe_ok = true;
          else if (name == "ReferenceToTrackerTransform")
            f.reference_to_tracker = parsePlusMatrix (value, results_xml, name), reference_ok = true;
          else if ((name == "ProbeToTrackerTransformStatus" || name == "ReferenceToTrackerTransformStatus") && value != "OK")
            probe_ok = reference_ok = false;
        }
      if (found == ndots && probe_ok && reference_ok)
        out.push_back (f);
    }
  };
  readFrames ("CalibrationData", data.calibration);
  readFrames ("ValidationData", data.validation);
  if (data.calibration.empty ())
    fail (results_xml, "no usable <CalibrationData> frame (all " + std::to_string (ndots) +
                           " wires segmented and both poses OK)");
  return data;
}

CalibrationErrors
nwireErrors (const NWireData &data, const std::vector<NWireFrame> &frames, const Eigen::Matrix4d &image_to_probe)
{
  CalibrationErrors e;
  const auto pts = middlePoints (data, frames);
  e.points = pts.size ();
  for (const auto &p : pts)
  {
    const double d = (imageToFrame (image_to_probe, p.pixel) - p.probe).norm ();
    e.errors_mm.push_back (d);
    e.mean_mm += d / pts.size ();
    e.max_mm = std::max (e.max_mm, d);
  }
  for (double d : e.errors_mm)
    e.stddev_mm += (d - e.mean_mm) * (d - e.mean_mm);
  e.stddev_mm = e.points > 1 ? std::sqrt (e.stddev_mm / (e.points - 1)) : 0.0;
  e.trimmed_mean_mm = trimmedMean (e.errors_mm, 0.95);
  // 2D: where each wire crosses the image plane, in pixels, against its segmented dot.
  const Eigen::Matrix4d probe_to_image = image_to_probe.inverse ();
  for (const auto &pat : data.patterns)
    for (const auto &w : pat.wires)
      e.wire_names.push_back (w.name);
  e.wire_mean_px.assign (e.wire_names.size (), Eigen::Vector2d::Zero ());
  std::vector<int> counts (e.wire_names.size (), 0);
  for (const auto &f : frames)
  {
    const Eigen::Matrix4d to_image = probe_to_image * phantomToProbe (data, f);
    for (std::size_t p = 0; p < data.patterns.size (); ++p)
      for (int k = 0; k < 3; ++k)
      {
        const auto &w = data.patterns[p].wires[k];
        const Eigen::Vector3d f0 = (to_image * w.front.homogeneous ()).head<3> (),
                              f1 = (to_image * w.back.homogeneous ()).head<3> ();
        if (std::fabs (f1.z () - f0.z ()) < 1e-12)
          continue;
        const double t = -f0.z () / (f1.z () - f0.z ());
        const Eigen::Vector2d hit = (f0 + t * (f1 - f0)).head<2> ();
        const std::size_t i = 3 * p + k;
        e.wire_mean_px[i] += f.dots[i] - hit;
        ++counts[i];
      }
  }
  for (std::size_t i = 0; i < counts.size (); ++i)
    if (counts[i])
      e.wire_mean_px[i] /= counts[i];
  return e;
}

NWireCalibrationResult
calibrateNWire (const NWireData &data, const NWireCalibrationOptions &o)
{
  if (data.calibration.size () < o.min_frames)
    throw std::invalid_argument ("N-wire calibration: " + std::to_string (data.calibration.size ()) +
                                 " calibration frames, at least " + std::to_string (o.min_frames) + " are needed");
  const auto pts = middlePoints (data, data.calibration);
  NWireCalibrationResult res;

  // Linear start: probe = c0·u + c1·v + t, three independent least-squares problems with design [u v 1].
  Eigen::MatrixXd A (pts.size (), 3), B (pts.size (), 3);
  for (std::size_t i = 0; i < pts.size (); ++i)
  {
    A.row (i) << pts[i].pixel.x (), pts[i].pixel.y (), 1.0;
    B.row (i) = pts[i].probe.transpose ();
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr (A);
  if (qr.rank () < 3)
    throw std::invalid_argument ("N-wire calibration: the middle-wire dots are collinear in the image (degenerate frames)");
  const Eigen::MatrixXd X = qr.solve (B);  // rows: c0ᵀ, c1ᵀ, tᵀ
  Eigen::Matrix4d lin = Eigen::Matrix4d::Identity ();
  lin.block<3, 1> (0, 0) = X.row (0).transpose ();
  lin.block<3, 1> (0, 1) = X.row (1).transpose ();
  lin.block<3, 1> (0, 3) = X.row (2).transpose ();
  res.initial = ImageToProbeParameters::fromMatrix (lin, o.estimate_shear);

  // Ceres: rotation (angle-axis), translation, two pixel scales; Huber loss on each 3D residual. Then, as PLUS's
  // own measure ignores the worst 5 % of points, re-solve without the worst trim_fraction (least trimmed).
  ImageToProbeParameters p = res.initial;
  double aa[3] = {p.angle_axis[0], p.angle_axis[1], p.angle_axis[2]},
         t[3] = {p.translation[0], p.translation[1], p.translation[2]}, s[3] = {p.scale[0], p.scale[1], p.shear};
  std::unique_ptr<ceres::Problem> problem;
  auto solve = [&] (const std::vector<char> &use) {
    problem.reset (new ceres::Problem);
    for (std::size_t i = 0; i < pts.size (); ++i)
      if (use[i])
        problem->AddResidualBlock (
            new ceres::AutoDiffCostFunction<MiddleWireResidual, 3, 3, 3, 3> (new MiddleWireResidual{pts[i].pixel, pts[i].probe}),
            o.robust_scale_mm > 0 ? new ceres::HuberLoss (o.robust_scale_mm) : nullptr, aa, t, s);
    if (!o.estimate_shear)
      problem->SetManifold (s, new ceres::SubsetManifold (3, {2}));
    const ceres::Solver::Summary summary = detail::solveCalibration (*problem, o.max_iterations, "N-wire calibration");
    res.ceres_iterations += int (summary.iterations.size ());
    res.ceres_summary = summary.BriefReport ();
  };
  std::vector<char> use (pts.size (), 1);
  solve (use);
  if (o.trim_fraction > 0)
  {
    ImageToProbeParameters first;
    first.angle_axis = Eigen::Vector3d (aa[0], aa[1], aa[2]);
    first.translation = Eigen::Vector3d (t[0], t[1], t[2]);
    first.scale = Eigen::Vector2d (s[0], s[1]);
    first.shear = s[2];
    const CalibrationErrors e = nwireErrors (data, data.calibration, first.matrix ());
    std::vector<std::size_t> order (pts.size ());
    std::iota (order.begin (), order.end (), 0);
    std::sort (order.begin (), order.end (), [&] (std::size_t a, std::size_t b) { return e.errors_mm[a] > e.errors_mm[b]; });
    const std::size_t drop = std::size_t (std::floor (o.trim_fraction * pts.size () + 0.5));
    for (std::size_t k = 0; k < drop && k + 8 < pts.size (); ++k)
      use[order[k]] = 0;
    solve (use);
  }
  res.refined.angle_axis = Eigen::Vector3d (aa[0], aa[1], aa[2]);
  res.refined.translation = Eigen::Vector3d (t[0], t[1], t[2]);
  res.refined.scale = Eigen::Vector2d (s[0], s[1]);
  res.refined.shear = s[2];
  res.image_to_probe = res.refined.matrix ();
  res.calibration = nwireErrors (data, data.calibration, res.image_to_probe);
  if (!data.validation.empty ())
    res.validation = nwireErrors (data, data.validation, res.image_to_probe);
  for (std::size_t i = 0; i < res.calibration.errors_mm.size (); ++i)
    if (res.calibration.errors_mm[i] > o.outlier_mm)
      res.outliers.push_back ({i, res.calibration.errors_mm[i]});

  // Uncertainty: (JᵀJ)⁻¹ scaled by the residual variance.
  double sum2 = 0;
  for (double d : res.calibration.errors_mm)
    sum2 += d * d;
  // The scale block is (sx, sy, shear) even with the shear held constant (its variance is then 0, and dropped).
  const detail::Uncertainty u =
      detail::calibrationUncertainty (*problem, {{aa, 3}, {t, 3}, {s, 3}}, sum2, 3 * pts.size (), o.estimate_shear ? 9 : 8, s);
  res.parameter_stddev = u.stddev;
  if (!o.estimate_shear && !res.parameter_stddev.empty ())
    res.parameter_stddev.pop_back ();
  res.poorly_conditioned = u.poorly_conditioned;
  res.conditioning_note = u.note;
  return res;
}

} // namespace pcl_neural_sdf
