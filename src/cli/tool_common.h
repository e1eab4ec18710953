// The command-line kit of the pcl_* tools (and of any other front-end): one run's arguments read once (CommandLine),
// the shape of main() (toolMain: help, --xml, one-line errors), JSON and text outputs, phase timing, Ctrl-C.
#pragma once

#include "cli/option_doc.h"
#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/cloud_io.h>
#include <pcl_neural_sdf/io/json_writer.h>
#include <pcl_neural_sdf/io/mesh_io.h>

#include <pcl/PolygonMesh.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
namespace cli
{
/** "1,2.5,3" → numbers; throws ToolError naming `option` on a token that is not a number. */
std::vector<double> numberList (const std::string &s, const std::string &option);

/** "-h", "-v", "-json", "-progress": options every tool has. */
std::vector<OptionDoc> commonOptionDocs ();
void printOptions (const std::vector<OptionDoc> &docs);

/** One run's arguments, read once when the tool starts: "--name" taken as "-name" for every documented option (how
  * Slicer passes flags), an argument starting with '-' that no doc names is a ToolError (negative numbers are
  * values), each value checked against its doc (integer, number, range, choice: a ToolError naming the option, the
  * value and what it must be), the rest are the positional arguments. Typed values are read with get(). */
class CommandLine
{
public:
  CommandLine (std::vector<std::string> arguments, const std::vector<OptionDoc> &docs);

  /** Whether the option (a switch or one with a value) was given. */
  bool has (const std::string &flag) const;
  /** The option's value as a T (an option given twice is refused when the command line is read); `value` is left
    * as it is when the option is not given. A value that is not a T is a ToolError. */
  template <typename T>
  void get (const std::string &flag, T &value) const
  {
    for (const std::string *text : values (flag))
    {
      std::istringstream s (*text);
      T v;
      if (!(s >> v) || !s.eof ())
        throw ToolError ("option " + flag + ": cannot parse '" + *text + "'");
      value = v;
    }
  }
  /** Arguments that are neither options nor option values, in order. */
  const std::vector<std::string> &positional () const { return positional_; }
  /** Every argument, the program first (after the "--name" rewrite). */
  const std::vector<std::string> &arguments () const { return arguments_; }

private:
  std::vector<const std::string *> values (const std::string &flag) const;
  std::vector<std::string> arguments_, positional_;
};
/** Strings are taken whole (titles may hold spaces). */
template <>
inline void
CommandLine::get<std::string> (const std::string &flag, std::string &value) const
{
  for (const std::string *text : values (flag))
    value = *text;
}

/** The shape of every tool's main(): -h/--help (or no argument) prints the help (exit 0, or 1 without arguments);
  * --xml prints the Slicer description (tools that have one); "--name" is taken as "-name" for every documented
  * option (how Slicer passes flags); the arguments are read into a CommandLine against `help.options`; then `run`
  * runs inside an OutputSet (its files move into place together when it returns 0; a failure, an exception or a
  * SIGTERM/SIGINT leaves every earlier output as it was and no temporary behind) and any exception becomes
  * "<name>: error: <what>" on one line, exit 1. */
int toolMain (int argc, char **argv, const char *name, const ToolHelp &help, int (*run) (const CommandLine &));


/** Writes text to a temporary name, then renames. Throws ToolError. */
void saveText (const std::string &path, const std::string &text);

/** `json` (one line + newline) to `path` via saveText, and "Wrote <path>" on stderr. */
void saveJson (const std::string &path, const Json &json);

/** Prints "Mesh: V vertices, F triangles, components, genus, watertight" and returns the topology. */
MeshTopology reportMesh (const pcl::PolygonMesh &mesh);

/** Ctrl-C sets the flag (a second Ctrl-C removes the temporary outputs and terminates). */
void installInterruptHandler ();
bool interrupted ();

/** "1h02m", "3m05s", "12.3s". */
std::string formatDuration (double seconds);


/** mesh_vertices, mesh_faces, components, genus, watertight. */
void addTopologyJson (Json &j, const MeshTopology &t);

/** Wall-clock phase timer printing PCL-tool style lines. */
class PhaseTimer
{
public:
  /** `key` names the phase in phases() (and JSON); `what` is printed. */
  void start (const std::string &key, const std::string &what);
  double stop (const std::string &detail = "");  ///< returns and prints the phase's seconds
  const std::map<std::string, double> &phases () const { return phases_; }

private:
  std::string current_;
  std::chrono::steady_clock::time_point t0_;
  std::map<std::string, double> phases_;
};

} // namespace cli
} // namespace pcl_neural_sdf
