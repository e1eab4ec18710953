#include "cli/tool_common.h"

#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/mesh/memory_limit.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iomanip>
#include <iostream>

namespace pcl_neural_sdf
{
namespace cli
{
namespace
{
std::atomic<bool> g_interrupted{false};

extern "C" void
onSecondInterrupt (int signal)
{
  removeTemporariesAndExit (signal);
}

extern "C" void
onInterrupt (int)
{
  g_interrupted = true;
  std::signal (SIGINT, onSecondInterrupt);  // a second Ctrl-C ends the process, leaving no temporary behind
}

} // namespace

std::vector<double>
numberList (const std::string &s, const std::string &option)
{
  std::vector<double> out;
  std::string t = s;
  std::replace (t.begin (), t.end (), ',', ' ');
  std::istringstream in (t);
  std::string tok;
  while (in >> tok)
  {
    char *end = nullptr;
    const double v = std::strtod (tok.c_str (), &end);
    if (end == tok.c_str () || *end)
      throw ToolError ("option " + option + ": '" + tok + "' is not a number");
    out.push_back (v);
  }
  return out;
}

int
toolMain (int argc, char **argv, const char *name, const ToolHelp &help, int (*run) (const CommandLine &))
{
  // Slicer passes "--flag value": the same as "-flag value" for every documented option.
  std::vector<std::string> args (argv, argv + argc);
  for (auto &a : args)
    if (a.size () > 2 && a.compare (0, 2, "--") == 0)
      for (const auto &d : help.options)
        if (d.name == a.substr (1))
          a = d.name;
  const auto print = [&] {
    std::fprintf (stderr, "%s\n\n", help.about.c_str ());
    for (std::size_t i = 0; i < help.usage.size (); ++i)
      std::fprintf (stderr, "%s %s %s\n", i == 0 ? "Usage:" : "      ", args[0].c_str (), help.usage[i].c_str ());
    if (!help.notes.empty ())
      std::fprintf (stderr, "\n%s\n", help.notes.c_str ());
    std::fprintf (stderr, "\nOptions (default in brackets):\n");
    printOptions (help.options);
    if (!help.slicer_category.empty ())
      std::fprintf (stderr, "  --xml                the 3D Slicer command-line module description (XML) on stdout\n");
  };
  for (std::size_t i = 1; i < args.size (); ++i)
    if (args[i] == "-h" || args[i] == "--help")
    {
      print ();
      return 0;
    }
  if (!help.slicer_category.empty () && args.size () == 2 && args[1] == "--xml")
  {
    std::fputs (slicerModuleXml (help).c_str (), stdout);
    return 0;
  }
  if (args.size () < 2)
  {
    print ();
    return 1;
  }
  removeTemporariesOnSignals ();
  try
  {
    OutputSet outputs;  // all of a run's files move into place together, only when it succeeds
    const CommandLine command_line (args, help.options);
    if (command_line.has ("-max_memory_gb"))
    {
      double gb = 0;
      command_line.get ("-max_memory_gb", gb);
      setMemoryLimit (gb * 1e9);
    }
    const int rc = run (command_line);
    if (rc == 0)
      outputs.commit ();
    return rc;
  }
  catch (const std::exception &e)
  {
    std::fprintf (stderr, "%s: error: %s\n", name, e.what ());
    return 1;
  }
}

std::vector<OptionDoc>
commonOptionDocs ()
{
  return {
      integerOption ("-progress", 100, "print progress every N iterations", 1, 1e9),
      {"-json", true, "", "write settings, timings and results as JSON"},
      {"-max_memory_gb", true, "80% of RAM", "refuse (before allocating) a grid that would need more memory, in GB",
       ValueType::number, 1e-3, 1e6, {}, true},
      {"-v", false, "off", "verbose PCL messages"},
      {"-h", false, "", "this help"},
  };
}

void
printOptions (const std::vector<OptionDoc> &docs)
{
  for (const auto &o : docs)
    std::fprintf (stderr, "  %-20s %s [%s]\n", (o.name + (o.takes_value ? " X" : "")).c_str (), o.help.c_str (),
                  o.default_value.c_str ());
}

CommandLine::CommandLine (std::vector<std::string> arguments, const std::vector<OptionDoc> &docs)
    : arguments_ (std::move (arguments))
{
  for (std::size_t i = 1; i < arguments_.size (); ++i)
  {
    const std::string &a = arguments_[i];
    auto it = std::find_if (docs.begin (), docs.end (), [&] (const OptionDoc &o) { return a == o.name; });
    if (it != docs.end ())
    {
      if (std::count (arguments_.begin () + 1, arguments_.begin () + std::ptrdiff_t (i), a) > 0)
        throw ToolError ("option " + a + " given twice: give it once");
      if (it->takes_value && i + 1 < arguments_.size () && arguments_[i + 1].empty ())
        throw ToolError ("option " + a + " needs a value, not an empty one");
      i += it->takes_value ? 1 : 0;
      continue;
    }
    // Negative numbers are values, not options.
    if (a.size () >= 2 && a[0] == '-' && !std::isdigit (static_cast<unsigned char> (a[1])) && a[1] != '.')
      throw ToolError ("unknown option '" + a + "' (see -h)");
    positional_.push_back (a);
  }
  checkOptionValues (arguments_, docs);
}

bool
CommandLine::has (const std::string &flag) const
{
  return std::find (arguments_.begin () + (arguments_.empty () ? 0 : 1), arguments_.end (), flag) != arguments_.end ();
}

std::vector<const std::string *>
CommandLine::values (const std::string &flag) const
{
  std::vector<const std::string *> out;
  for (std::size_t i = 1; i < arguments_.size (); ++i)
  {
    if (arguments_[i] != flag)
      continue;
    if (i + 1 >= arguments_.size ())
      throw ToolError ("option " + flag + " needs a value");
    out.push_back (&arguments_[i + 1]);
  }
  return out;
}

void
saveJson (const std::string &path, const Json &json)
{
  saveText (path, json.str () + "\n");
  std::fprintf (stderr, "Wrote %s\n", path.c_str ());
}

void
saveText (const std::string &path, const std::string &text)
{
  writeFileAtomically (path, text);
}

MeshTopology
reportMesh (const pcl::PolygonMesh &mesh)
{
  const MeshTopology t = computeMeshTopology (mesh);
  std::fprintf (stderr, "Mesh: %zu vertices, %zu triangles, %zu component(s), genus %ld, %s\n", t.vertices, t.faces,
                t.components, t.genus, t.watertight ? "watertight" : "NOT watertight");
  return t;
}

void
addTopologyJson (Json &j, const MeshTopology &t)
{
  j.set ("mesh_vertices", t.vertices)
      .set ("mesh_faces", t.faces)
      .set ("components", t.components)
      .set ("genus", t.genus)
      .set ("watertight", t.watertight);
}

void
installInterruptHandler ()
{
  std::signal (SIGINT, onInterrupt);
}

bool
interrupted ()
{
  return g_interrupted;
}

std::string
formatDuration (double s)
{
  char buf[64];
  if (!std::isfinite (s) || s < 0)
    return "?";
  if (s >= 3600)
    std::snprintf (buf, sizeof buf, "%dh%02dm", int (s / 3600), int (std::fmod (s, 3600) / 60));
  else if (s >= 60)
    std::snprintf (buf, sizeof buf, "%dm%02ds", int (s / 60), int (std::fmod (s, 60)));
  else
    std::snprintf (buf, sizeof buf, "%.1fs", s);
  return buf;
}

void
PhaseTimer::start (const std::string &key, const std::string &what)
{
  current_ = key;
  t0_ = std::chrono::steady_clock::now ();
  std::fprintf (stderr, "> %s ", what.c_str ());
  std::fflush (stderr);
}

double
PhaseTimer::stop (const std::string &detail)
{
  const double s = std::chrono::duration<double> (std::chrono::steady_clock::now () - t0_).count ();
  phases_[current_ + "_s"] += s;
  std::fprintf (stderr, "[done, ");
  std::fprintf (stderr, "%.3f", s);
  std::fprintf (stderr, " s%s%s]\n", detail.empty () ? "" : " : ", detail.c_str ());
  return s;
}

} // namespace cli
} // namespace pcl_neural_sdf
