// JSON reports (the tools' -json, the benchmarks' rows): a small ordered object writer, no parser.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace pcl_neural_sdf
{
/** A JSON object whose keys keep the order they were set in; values are numbers (non-finite ones as null), strings,
  * booleans or nested objects. str() is indented, one key a line. */
class Json
{
public:
  Json &set (const std::string &key, double v);
  Json &set (const std::string &key, long v);
  Json &set (const std::string &key, int v) { return set (key, static_cast<long> (v)); }
  Json &set (const std::string &key, std::size_t v) { return set (key, static_cast<long> (v)); }
  Json &set (const std::string &key, bool v);
  Json &set (const std::string &key, const std::string &v);
  Json &set (const std::string &key, const char *v) { return set (key, std::string (v)); }
  Json &set (const std::string &key, const Json &v);
  std::string str (int indent = 0) const;

private:
  std::vector<std::pair<std::string, std::string>> items_;  // key, serialised value
  std::vector<Json> nested_;
};
} // namespace pcl_neural_sdf
