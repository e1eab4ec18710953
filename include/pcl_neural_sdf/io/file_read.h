#pragma once

#include <cstdint>
#include <string>

namespace pcl_neural_sdf
{
/** The size of a regular file; throws std::runtime_error "<path>: cannot open for reading" or "<path>: not a regular
  * file (a directory?)". Every reader calls it before opening, so a directory or a device is named as such, and the
  * file is remembered as an input of this run (isInputOfThisRun). */
std::uint64_t regularFileSize (const std::string &path);

/** Whether `path` is a file this process has read (regularFileSize saw it): the same device and inode, whatever
  * the name (a link, "./a" for "a"). writeAtomically refuses to replace such a file. */
bool isInputOfThisRun (const std::string &path);

/** The whole regular file, refused beyond `max_bytes` ("<path>: larger than <max_bytes> bytes"). */
std::string readWholeFile (const std::string &path, std::uint64_t max_bytes = std::uint64_t (1) << 34);

/** Throws std::runtime_error "<path>: <what>", the form of every reader's error. */
[[noreturn]] void failReading (const std::string &path, const std::string &what);
} // namespace pcl_neural_sdf
