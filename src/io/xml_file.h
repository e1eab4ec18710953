// Internal: reading the XML files of PLUS (device-set configurations, calibration results) with one error style.
#pragma once

#include <boost/property_tree/ptree.hpp>

#include <string>

namespace pcl_neural_sdf
{
namespace detail
{
/** The whole file as a property tree; throws std::runtime_error "<path>: cannot parse XML: <why> (line N)" when it
  * is missing or malformed. */
boost::property_tree::ptree readXmlFile (const std::string &path);
} // namespace detail
} // namespace pcl_neural_sdf
