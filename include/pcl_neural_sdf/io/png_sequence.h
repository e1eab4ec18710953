#pragma once

#include <pcl_neural_sdf/io/tracked_sequence.h>

#include <string>

namespace pcl_neural_sdf
{
/** A folder of PNG masks plus a CSV of poses, for users without PLUS. poses.csv has a header line and one line per
  * frame: `file,timestamp,m00,m01,…,m33` (ProbeToTracker row-major, 16 numbers); the PNGs are 8-bit grey. */
TrackedSequence readPngFolder (const std::string &folder);

/** Writes frame_0000.png … and poses.csv (ProbeToTracker of each frame) into an existing folder. */
void writePngFolder (const std::string &folder, const TrackedSequence &sequence);
} // namespace pcl_neural_sdf
