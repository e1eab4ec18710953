// Writing outputs so that a failed or interrupted run never leaves a half-written file or destroys an existing one.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** The extension of `path` in lower case with its dot (".ply"), or "" (a dot in a folder name does not count). */
std::string lowerExtension (const std::string &path);

/** Where an output is written before it is complete: a hidden sibling "<folder>/.<name>.partial.<pid><ext>" — the same
  * file system (so the final rename is atomic) and the same extension (for writers that choose the format by it). */
std::string temporaryName (const std::string &path);

/** Calls `write` with a temporary name (temporaryName); when it returns true, moves the file into place at `path`.
  * When it returns false or throws, the temporary file is removed and `path` is left as it was. Throws
  * std::runtime_error "<path>: cannot write" / "<path>: cannot move the written file into place". */
void writeAtomically (const std::string &path, const std::function<bool (const std::string &temporary)> &write);

/** The outputs of one run written as a set: while an OutputSet exists, writeAtomically leaves each finished file under
  * its temporary name and commit() moves them all into place at the end, so a run that fails (or is stopped) part way
  * leaves every earlier output as it was, never a mix of new and old. Destroyed without commit(), it removes the
  * temporaries. The same output named twice in one set is refused. One set at a time (the tools open it in main). */
class OutputSet
{
public:
  OutputSet ();
  ~OutputSet ();
  OutputSet (const OutputSet &) = delete;
  OutputSet &operator= (const OutputSet &) = delete;
  /** Renames every finished temporary into place, in the order they were written. Throws std::runtime_error naming
    * the file that cannot be moved. */
  void commit ();
};

/** SIGTERM, SIGHUP and a second SIGINT remove every temporary output of this process (of writeAtomically, finished
  * or not) before the process ends with the signal. SIGKILL cannot be caught: it may leave a hidden
  * ".<name>.partial.<pid>" file, never a half-written output under its own name. Call once, early in main. */
void removeTemporariesOnSignals ();

/** For an interrupt handler of its own (the first Ctrl-C stops training): removes the temporaries, then ends the
  * process with `signal`. Async-signal-safe. */
[[noreturn]] void removeTemporariesAndExit (int signal);

/** `bytes` to `path` through writeAtomically. */
void writeFileAtomically (const std::string &path, const std::string &bytes);

/** Fails early (before hours of work) when `path` cannot be an output: its extension is not one of `extensions`
  * (e.g. {".ply", ".stl"}; empty: any), it is a directory, or its folder is not writable. Leaves nothing behind.
  * Throws std::runtime_error naming the path. */
void checkWritable (const std::string &path, const std::vector<std::string> &extensions);
} // namespace pcl_neural_sdf
