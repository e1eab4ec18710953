#pragma once

#include <Eigen/Core>

#include <string>
#include <utility>
#include <vector>

namespace pcl_neural_sdf
{
/** A transform From→To from a PLUS device-set config (<CoordinateDefinitions><Transform From=… To=… Matrix=…>).
  * Throws std::runtime_error naming the file when it is unreadable or lacks the transform. */
Eigen::Matrix4d readConfigTransform (const std::string &config_path, const std::string &from, const std::string &to,
                                     double *error = nullptr);

/** Writes a minimal PLUS device-set config holding the given transforms ("From", "To", matrix), each with its
  * Error attribute (mm; 0 where `errors` has no entry). Atomic (temporary name, then rename). */
void writeConfig (const std::string &path, const std::vector<std::pair<std::pair<std::string, std::string>, Eigen::Matrix4d>> &transforms,
                  const std::vector<double> &errors = {});
} // namespace pcl_neural_sdf
