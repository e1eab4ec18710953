// One fuzz target per reader (fuzz_targets.cpp). Built two ways from the same source:
//  - with clang's libFuzzer (scripts/fuzz.sh): one fuzzer binary per target, whose LLVMFuzzerTestOneInput calls the
//    target named by PNS_FUZZ_TARGET_NAME (fuzz_support.cpp);
//  - with the normal build: fuzz_replay, which CI runs over test/fuzz/corpus/<target>/ and
//    test/fuzz/regressions/<target>/ (every input a fuzzer ever crashed on stays there).
// A target feeds the bytes to the library's reader through a file (the readers take paths, as users do) and accepts
// any std::exception: a clean error is the expected outcome for garbage. A crash, a sanitizer report, a hang or an
// allocation beyond the fuzzer's -rss_limit_mb is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace pns_fuzz
{
using Target = int (*) (const std::uint8_t *data, std::size_t size);
bool registerTarget (const char *name, Target target);

/** Writes `data` to a per-process scratch file ending in `extension` (in /dev/shm when there is one) and returns its
  * path; the next call with the same extension overwrites it. */
std::string scratchFile (const std::uint8_t *data, std::size_t size, const std::string &extension);

/** Runs `read` and swallows what a reader may throw on bad input. */
template <typename F>
int
expectCleanError (F &&read)
{
  try
  {
    read ();
  }
  catch (const std::exception &)
  {
  }
  return 0;
}
} // namespace pns_fuzz

/** Defines and registers the target `name` (one function body). */
#define PNS_FUZZ_TARGET(name)                                                                                          \
  static int fuzz_##name (const std::uint8_t *data, std::size_t size);                                                 \
  static const bool registered_##name = pns_fuzz::registerTarget (#name, fuzz_##name);                                 \
  static int fuzz_##name (const std::uint8_t *data, std::size_t size)
