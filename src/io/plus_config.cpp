// PLUS device-set configuration files: the transforms of <CoordinateDefinitions>.
#include <pcl_neural_sdf/io/plus_config.h>
#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>

#include "io/sequence_format.h"
#include "io/xml_file.h"

#include <boost/property_tree/ptree.hpp>

#include <Eigen/LU>

#include <cmath>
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
  if (defs)
    for (const auto &c : *defs)
    {
      if (c.first != "Transform")
        continue;
      const auto attrs = c.second.get_child_optional ("<xmlattr>");
      if (!attrs)
        continue;
      const pt::ptree &a = *attrs;
      if (a.get<std::string> ("From", "") == from && a.get<std::string> ("To", "") == to)
      {
        const Eigen::Matrix4d m = parsePlusMatrix (a.get<std::string> ("Matrix", ""), config_path, from + "To" + to);
        if (error)
          *error = a.get<double> ("Error", -1.0);
        return m;
      }
      if (a.get<std::string> ("From", "") == to && a.get<std::string> ("To", "") == from)
      {
        const Eigen::Matrix4d m = parsePlusMatrix (a.get<std::string> ("Matrix", ""), config_path, to + "To" + from);
        if (error)
          *error = a.get<double> ("Error", -1.0);
        return m.inverse ();
      }
    }
  fail (config_path, "no <Transform From=\"" + from + "\" To=\"" + to + "\"> in <CoordinateDefinitions>");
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
