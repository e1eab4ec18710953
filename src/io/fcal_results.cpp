// PLUS fCal's results: the segmented N-wire frames with their poses, and the phantom of the device-set config.
#include <pcl_neural_sdf/io/fcal_results.h>
#include <pcl_neural_sdf/io/plus_config.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>

#include "io/xml_file.h"

#include <boost/property_tree/ptree.hpp>

#include <Eigen/Dense>

#include <cmath>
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

/** Which N-wire pattern and wire (0–2) a wire's name is. */
using WireSlots = std::map<std::string, std::pair<std::size_t, int>>;

/** The config's N-wire patterns (3 wires each, end points in the phantom frame) into data.patterns; their wires'
  * slots by name. */
WireSlots
readNWirePatterns (const pt::ptree &config, const std::string &config_xml, NWireData &data)
{
  const auto geometry = config.get_child_optional ("PlusConfiguration.PhantomDefinition.Geometry");
  if (!geometry)
    fail (config_xml, "no <PhantomDefinition><Geometry> (an fCal device-set config is needed)");
  WireSlots wire_slot;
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
  if (data.patterns.empty ())
    fail (config_xml, "no <Pattern Type=\"NWire\"> in <PhantomDefinition><Geometry>");
  return wire_slot;
}

/** The frames of one results section (CalibrationData, ValidationData) whose every wire is segmented and whose two
  * poses are OK and rigid; the first tracked frame's size goes to data.image_size. */
void
readNWireFrames (const pt::ptree &root, const char *section, const WireSlots &wire_slot, std::size_t ndots,
                 const std::string &results_xml, NWireData &data, std::vector<NWireFrame> &out)
{
  const auto sec = root.get_child_optional (std::string ("ErrorReport.") + section);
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
    {
      const std::string stamp = tf->get<std::string> ("<xmlattr>.Timestamp", "");
      char *end = nullptr;
      const double t = stamp.empty () ? std::nan ("") : std::strtod (stamp.c_str (), &end);
      if (!stamp.empty () && (end == stamp.c_str () || *end != '\0' || !std::isfinite (t)))
        fail (results_xml, std::string (section) + ": TrackedFrame Timestamp '" + stamp + "' is not a number");
      f.timestamp = t;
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
    if (probe_ok && reference_ok && (!isRigid (f.probe_to_tracker) || !isRigid (f.reference_to_tracker)))
      fail (results_xml, std::string (section) + " frame " + fr.second.get<std::string> ("<xmlattr>.Index", "?") +
                             ": a pose is not a rigid transform (singular, scaled or sheared)");
    if (found == ndots && probe_ok && reference_ok)
      out.push_back (f);
  }
}
} // namespace

NWireData
readFcalNWireData (const std::string &results_xml, const std::string &config_xml)
{
  NWireData data;
  const WireSlots wire_slot = readNWirePatterns (detail::readXmlFile (config_xml), config_xml, data);
  data.phantom_to_reference = readConfigTransform (config_xml, "Phantom", "Reference");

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
  readNWireFrames (*root, "CalibrationData", wire_slot, ndots, results_xml, data, data.calibration);
  readNWireFrames (*root, "ValidationData", wire_slot, ndots, results_xml, data, data.validation);
  if (data.calibration.empty ())
    fail (results_xml, "no usable <CalibrationData> frame (all " + std::to_string (ndots) +
                           " wires segmented and both poses OK)");
  return data;
}
} // namespace pcl_neural_sdf
