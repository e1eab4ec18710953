#include "fuzz_target.h"

#include <cstdio>
#include <map>
#include <stdexcept>
#include <sys/stat.h>
#include <unistd.h>

namespace pns_fuzz
{
std::map<std::string, Target> &
targets ()
{
  static std::map<std::string, Target> t;
  return t;
}

bool
registerTarget (const char *name, Target target)
{
  targets ()[name] = target;
  return true;
}

std::string
scratchFile (const std::uint8_t *data, std::size_t size, const std::string &extension)
{
  struct stat st;
  const std::string dir = ::stat ("/dev/shm", &st) == 0 && S_ISDIR (st.st_mode) ? "/dev/shm" : "/tmp";
  const std::string path = dir + "/pns_fuzz_" + std::to_string (::getpid ()) + extension;
  std::FILE *f = std::fopen (path.c_str (), "wb");
  if (!f || std::fwrite (data, 1, size, f) != size || std::fclose (f) != 0)
    throw std::runtime_error (path + ": cannot write the fuzz input");
  return path;
}
} // namespace pns_fuzz

#ifdef PNS_FUZZ_TARGET_NAME
// The libFuzzer entry point of a fuzzer binary built for one target (targets register before main).
extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t *data, std::size_t size)
{
  static const pns_fuzz::Target target = pns_fuzz::targets ().at (PNS_FUZZ_TARGET_NAME);
  return target (data, size);
}
#endif
