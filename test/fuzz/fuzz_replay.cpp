// Replays inputs through the fuzz targets in the normal (gcc) build: `fuzz_replay <target> <file or folder>...`.
// Exit 0 when every input ends in a clean error or success; a crash ends the process (ctest reports it). Without
// arguments, lists the targets.
#include "fuzz_target.h"

#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

namespace pns_fuzz
{
std::map<std::string, Target> &targets ();
}

namespace
{
void
collect (const std::string &path, std::vector<std::string> &files)
{
  struct stat st;
  if (::stat (path.c_str (), &st) != 0)
    return;  // a target without regressions yet has no folder
  if (!S_ISDIR (st.st_mode))
  {
    files.push_back (path);
    return;
  }
  DIR *d = ::opendir (path.c_str ());
  if (!d)
    return;
  std::vector<std::string> names;
  while (const dirent *e = ::readdir (d))
    if (e->d_name[0] != '.')
      names.push_back (e->d_name);
  ::closedir (d);
  std::sort (names.begin (), names.end ());
  for (const auto &n : names)
    collect (path + "/" + n, files);
}
} // namespace

int
main (int argc, char **argv)
{
  auto &targets = pns_fuzz::targets ();
  if (argc < 2 || !targets.count (argv[1]))
  {
    std::fprintf (stderr, "usage: fuzz_replay <target> <file or folder>...\ntargets:");
    for (const auto &t : targets)
      std::fprintf (stderr, " %s", t.first.c_str ());
    std::fprintf (stderr, "\n");
    return argc < 2 ? 0 : 1;
  }
  std::vector<std::string> files;
  for (int i = 2; i < argc; ++i)
    collect (argv[i], files);
  for (const auto &f : files)
  {
    std::ifstream in (f, std::ios::binary);
    const std::string bytes ((std::istreambuf_iterator<char> (in)), std::istreambuf_iterator<char> ());
    std::fprintf (stderr, "%s %s (%zu bytes)\n", argv[1], f.c_str (), bytes.size ());
    targets[argv[1]] (reinterpret_cast<const std::uint8_t *> (bytes.data ()), bytes.size ());
  }
  std::printf ("%s: %zu input(s) replayed, no crash\n", argv[1], files.size ());
  return 0;
}
