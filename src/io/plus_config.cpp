// PLUS device-set configuration files: the transforms of <CoordinateDefinitions>.
#include <pcl_neural_sdf/io/plus_config.h>
#include "io/printable.h"
#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>

#include "io/sequence_format.h"
#include "io/xml_file.h"

#include <boost/property_tree/ptree.hpp>

#include <Eigen/LU>

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace pcl_neural_sdf
{
using namespace detail;

Eigen::Matrix4d
readConfigTransform (const std::string &config_path, const std::string &from, const std::string &to, double *error)
{
  namespace pt = boost::property_tree;
  const pt::ptree tree = detail::readXmlFile (config_path);
  const auto root = tree.get_child_optional ("PlusConfiguration");
  if (!root)
    fail (config_path, "not a PLUS configuration (no <PlusConfiguration>)");
  const auto defs = root->get_child_optional ("CoordinateDefinitions");
  // Every transform between the two frames, either way round: more than one is ambiguous, not "the first".
  int found = 0;
  Eigen::Matrix4d result = Eigen::Matrix4d::Identity ();
  double result_error = -1.0;
  if (defs)
    for (const auto &c : *defs)
    {
      if (c.first != "Transform")
        continue;
      const auto attrs = c.second.get_child_optional ("<xmlattr>");
      if (!attrs)
        continue;
      const pt::ptree &a = *attrs;
      const std::string f = a.get<std::string> ("From", ""), t = a.get<std::string> ("To", "");
      const bool forward = f == from && t == to, backward = f == to && t == from;
      if (!forward && !backward)
        continue;
      ++found;
      const Eigen::Matrix4d m = parsePlusMatrix (a.get<std::string> ("Matrix", ""), config_path, f + "To" + t);
      result = forward ? m : Eigen::Matrix4d (m.inverse ());
      const std::string e = a.get<std::string> ("Error", "");
      char *end = nullptr;
      result_error = e.empty () ? -1.0 : std::strtod (e.c_str (), &end);
      if (!e.empty () && (end == e.c_str () || *end != '\0'))
        fail (config_path, "the Error of <Transform From=\"" + printable (f) + "\" To=\"" + printable (t) + "\"> is not a number");
    }
  if (found > 1)
    fail (config_path, std::to_string (found) + " transforms between " + from + " and " + to +
                           " in <CoordinateDefinitions>: keep one");
  if (found == 0)
    fail (config_path, "no <Transform From=\"" + from + "\" To=\"" + to + "\"> in <CoordinateDefinitions>");
  if (error)
    *error = result_error;
  return result;
}

void
writeConfig (const std::string &path,
             const std::vector<std::pair<std::pair<std::string, std::string>, Eigen::Matrix4d>> &transforms,
             const std::vector<double> &errors)
{
  std::ostringstream s;
  s << "<PlusConfiguration version=\"2.1\">\n  <CoordinateDefinitions>\n";
  for (std::size_t i = 0; i < transforms.size (); ++i)
  {
    const auto &t = transforms[i];
    if (!t.second.allFinite () || (i < errors.size () && !std::isfinite (errors[i])))
      fail (path, "not written: the " + t.first.first + "->" + t.first.second + " transform or its error is not finite");
    s << "    <Transform From=\"" << t.first.first << "\" To=\"" << t.first.second << "\" Matrix=\""
      << formatMatrix (t.second) << "\" Error=\"" << (i < errors.size () ? errors[i] : 0.0) << "\" />\n";
  }
  s << "  </CoordinateDefinitions>\n</PlusConfiguration>\n";
  writeFileAtomically (path, s.str ());
}
} // namespace pcl_neural_sdf
