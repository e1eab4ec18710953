#include "tool_common.h"

#include <pcl_neural_sdf/io/atomic_file.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iomanip>
#include <iostream>

namespace pcl_neural_sdf
{
namespace tools
{
namespace
{
std::atomic<bool> g_interrupted{false};

void
onInterrupt (int)
{
  g_interrupted = true;
  std::signal (SIGINT, SIG_DFL);  // a second Ctrl-C ends the process
}

std::string
quote (const std::string &s)
{
  std::ostringstream o;
  o << '"';
  for (char c : s)
  {
    switch (c)
    {
    case '"': o << "\\\""; break;
    case '\\': o << "\\\\"; break;
    case '\n': o << "\\n"; break;
    case '\t': o << "\\t"; break;
    default:
      if (static_cast<unsigned char> (c) < 0x20)
        o << "\\u" << std::hex << std::setw (4) << std::setfill ('0') << int (c) << std::dec;
      else
        o << c;
    }
  }
  o << '"';
  return o.str ();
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
toolMain (int argc, char **argv, const char *name, const ToolHelp &help, int (*run) (int, char **))
{
  // Slicer passes "--flag value": the same as "-flag value" for every documented option.
  std::vector<std::string> args (argv, argv + argc);
  for (auto &a : args)
    if (a.size () > 2 && a.compare (0, 2, "--") == 0)
      for (const auto &d : help.options)
        if (d.name == a.substr (1))
          a = d.name;
  std::vector<char *> av;
  for (auto &a : args)
    av.push_back (&a[0]);
  av.push_back (nullptr);
  argv = av.data ();
  const auto print = [&] {
    std::fprintf (stderr, "%s\n\n", help.about.c_str ());
    for (std::size_t i = 0; i < help.usage.size (); ++i)
      std::fprintf (stderr, "%s %s %s\n", i == 0 ? "Usage:" : "      ", argv[0], help.usage[i].c_str ());
    if (!help.notes.empty ())
      std::fprintf (stderr, "\n%s\n", help.notes.c_str ());
    std::fprintf (stderr, "\nOptions (default in brackets):\n");
    printOptions (help.options);
    if (!help.slicer_category.empty ())
      std::fprintf (stderr, "  --xml                the 3D Slicer command-line module description (XML) on stdout\n");
  };
  for (int i = 1; i < argc; ++i)
    if (std::string (argv[i]) == "-h" || std::string (argv[i]) == "--help")
    {
      print ();
      return 0;
    }
  if (!help.slicer_category.empty () && argc == 2 && std::string (argv[1]) == "--xml")
  {
    std::fputs (slicerModuleXml (help).c_str (), stdout);
    return 0;
  }
  if (argc < 2)
  {
    print ();
    return 1;
  }
  try
  {
    checkOptionValues (argc, argv, help.options);
    return run (argc, argv);
  }
  catch (const std::exception &e)
  {
    std::fprintf (stderr, "%s: error: %s\n", name, e.what ());
    return 1;
  }
}

std::string
num (double v)
{
  std::ostringstream o;
  o << v;
  return o.str ();
}

std::vector<OptionDoc>
commonOptionDocs ()
{
  return {
      integerOption ("-progress", 100, "print progress every N iterations", 1, 1e9),
      {"-json", true, "", "write settings, timings and results as JSON"},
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

void
rejectUnknown (int argc, char **argv, const std::vector<OptionDoc> &docs)
{
  std::vector<std::string> known;
  for (const auto &d : docs)
    known.push_back (d.name);
  known.push_back ("--help");
  rejectUnknownOptions (argc, argv, known);
}

std::vector<std::string>
positionalArguments (int argc, char **argv, const std::vector<OptionDoc> &docs)
{
  std::vector<std::string> out;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto it = std::find_if (docs.begin (), docs.end (), [&] (const OptionDoc &o) { return a == o.name; });
    if (it != docs.end ())
    {
      i += it->takes_value ? 1 : 0;
      continue;
    }
    out.push_back (a);
  }
  return out;
}

bool
hasSwitch (int argc, char **argv, const std::string &name)
{
  for (int i = 1; i < argc; ++i)
    if (argv[i] == name)
      return true;
  return false;
}


void
rejectUnknownOptions (int argc, char **argv, const std::vector<std::string> &known)
{
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a.size () < 2 || a[0] != '-')
      continue;
    // Negative numbers are values, not options.
    if (std::isdigit (static_cast<unsigned char> (a[1])) || a[1] == '.')
      continue;
    if (std::find (known.begin (), known.end (), a) == known.end ())
      throw ToolError ("unknown option '" + a + "' (see -h)");
  }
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

Json &
Json::set (const std::string &key, double v)
{
  std::ostringstream o;
  if (std::isfinite (v))
    o << std::setprecision (10) << v;
  else
    o << "null";
  items_.emplace_back (key, o.str ());
  return *this;
}

Json &
Json::set (const std::string &key, long v)
{
  items_.emplace_back (key, std::to_string (v));
  return *this;
}

Json &
Json::set (const std::string &key, bool v)
{
  items_.emplace_back (key, v ? "true" : "false");
  return *this;
}

Json &
Json::set (const std::string &key, const std::string &v)
{
  items_.emplace_back (key, quote (v));
  return *this;
}

Json &
Json::set (const std::string &key, const Json &v)
{
  items_.emplace_back (key, "\x01");  // placeholder: nested objects are serialised with indentation in str()
  nested_.push_back (v);
  return *this;
}

std::string
Json::str (int indent) const
{
  const std::string pad (indent + 2, ' '), end_pad (indent, ' ');
  std::ostringstream o;
  o << "{\n";
  std::size_t nested = 0;
  for (std::size_t i = 0; i < items_.size (); ++i)
  {
    o << pad << quote (items_[i].first) << ": ";
    if (items_[i].second == "\x01")
      o << nested_[nested++].str (indent + 2);
    else
      o << items_[i].second;
    o << (i + 1 < items_.size () ? ",\n" : "\n");
  }
  o << end_pad << "}";
  return o.str ();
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

} // namespace tools
} // namespace pcl_neural_sdf
