#include <pcl_neural_sdf/mesh/memory_limit.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <unistd.h>

namespace pcl_neural_sdf
{
namespace
{
std::atomic<double> g_limit{0};  // 0: not set

double
physicalMemory ()
{
  const long pages = ::sysconf (_SC_PHYS_PAGES), page = ::sysconf (_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? double (pages) * double (page) : 8e9;
}
} // namespace

double
memoryLimit ()
{
  const double set = g_limit.load ();
  return set > 0 ? set : 0.8 * physicalMemory ();
}

void
setMemoryLimit (double bytes)
{
  if (!(bytes > 0) || !std::isfinite (bytes))
    throw std::invalid_argument ("the memory limit must be a positive number of bytes");
  g_limit = bytes;
}

void
checkMemory (double bytes, const std::string &what, const std::string &hint)
{
  const double limit = memoryLimit ();
  if (!(bytes <= limit))
  {
    char buf[160];
    std::snprintf (buf, sizeof buf, " would need %.3g GB, more than the memory limit of %.3g GB (-max_memory_gb)",
                   bytes / 1e9, limit / 1e9);
    throw std::runtime_error (what + buf + (hint.empty () ? "" : ": " + hint));
  }
}
} // namespace pcl_neural_sdf
