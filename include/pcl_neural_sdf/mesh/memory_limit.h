// One limit on how much memory a single allocation of this library may take (a voxel grid, a field's grid, the Eq. 1
// points): a request above it is refused, with the estimate, before anything is allocated.
#pragma once

#include <string>

namespace pcl_neural_sdf
{
/** The limit in bytes: by default 80 % of the machine's physical memory (sysconf), or what setMemoryLimit set. */
double memoryLimit ();
/** Sets the limit (bytes > 0); the tools' -max_memory_gb. Throws std::invalid_argument otherwise. */
void setMemoryLimit (double bytes);

/** Throws std::runtime_error "<what> would need 12.3 GB, more than the memory limit of 8.0 GB (-max_memory_gb): <hint>"
  * when `bytes` exceeds memoryLimit(). */
void checkMemory (double bytes, const std::string &what, const std::string &hint);
} // namespace pcl_neural_sdf
