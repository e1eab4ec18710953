// Segmented image points with their poses, one CSV line per point (pcl_us_calibrate -mode point / plane).
#include <pcl_neural_sdf/io/tracked_points_csv.h>
#include <pcl_neural_sdf/io/file_read.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace pcl_neural_sdf
{
std::vector<TrackedImagePoints>
readTrackedImagePointsCsv (const std::string &path)
{
  regularFileSize (path);
  std::ifstream f (path);
  if (!f)
    throw std::runtime_error (path + ": cannot open for reading");
  std::string line;
  std::getline (f, line);  // header
  std::map<long, TrackedImagePoints> frames;
  std::size_t lineno = 1;
  while (std::getline (f, line))
  {
    ++lineno;
    if (line.find_first_not_of (" \t\r") == std::string::npos)
      continue;
    std::replace (line.begin (), line.end (), ',', ' ');
    std::istringstream ls (line);
    long id;
    double v[34];
    bool ok = bool (ls >> id);
    for (int i = 0; ok && i < 34; ++i)
      ok = bool (ls >> v[i]) && std::isfinite (v[i]);
    if (!ok)
      throw std::runtime_error (path + ": line " + std::to_string (lineno) +
                                ": expected frame,u,v, 16 numbers of ProbeToTracker and 16 of ReferenceToTracker (finite)");
    Eigen::Matrix4d p, r;
    for (int i = 0; i < 16; ++i)
    {
      p (i / 4, i % 4) = v[2 + i];
      r (i / 4, i % 4) = v[18 + i];
    }
    if (!isRigid (p) || !isRigid (r))
      throw std::runtime_error (path + ": line " + std::to_string (lineno) + ": " +
                                (isRigid (p) ? "ReferenceToTracker" : "ProbeToTracker") +
                                " is not a rigid transform (singular, scaled or sheared)");
    auto it = frames.find (id);
    if (it == frames.end ())
      it = frames.emplace (id, TrackedImagePoints{{}, p, r}).first;
    else if (!it->second.probe_to_tracker.isApprox (p, 1e-9) || !it->second.reference_to_tracker.isApprox (r, 1e-9))
      throw std::runtime_error (path + ": line " + std::to_string (lineno) + ": frame " + std::to_string (id) +
                                " has two different poses");
    it->second.pixels.emplace_back (v[0], v[1]);
  }
  std::vector<TrackedImagePoints> out;
  for (auto &kv : frames)
    out.push_back (kv.second);
  if (out.empty ())
    throw std::runtime_error (path + ": no points");
  return out;
}
} // namespace pcl_neural_sdf
