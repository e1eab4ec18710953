#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** One tracked frame with segmented image points: the point target's dot, or points along the wall's line. */
struct TrackedImagePoints
{
  std::vector<Eigen::Vector2d> pixels;
  Eigen::Matrix4d probe_to_tracker = Eigen::Matrix4d::Identity ();
  Eigen::Matrix4d reference_to_tracker = Eigen::Matrix4d::Identity ();
};

/** Reads frames from a CSV: a header line, then one line per segmented point:
  * frame,u,v,ProbeToTracker (16 numbers, row-major),ReferenceToTracker (16 numbers). Lines of the same frame number
  * form one frame (their poses must agree). Throws std::runtime_error naming the file and line. */
std::vector<TrackedImagePoints> readTrackedImagePointsCsv (const std::string &path);
} // namespace pcl_neural_sdf
