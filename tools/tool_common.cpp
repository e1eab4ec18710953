#include "tool_common.h"

#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/vtk_messages.h>

#include <pcl/console/print.h>
#include <pcl/io/obj_io.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/io/vtk_io.h>
#include <pcl/io/vtk_lib_io.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <set>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <sys/stat.h>
#include <unistd.h>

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
folderOf (const std::string &path)
{
  const auto slash = path.find_last_of ('/');
  return slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr (0, slash));
}

/** A sibling of `path` with the same extension, so writers that look at the extension still work. */
std::string
temporaryName (const std::string &path)
{
  const auto slash = path.find_last_of ('/');
  const std::string dir = slash == std::string::npos ? "" : path.substr (0, slash + 1);
  const std::string base = slash == std::string::npos ? path : path.substr (slash + 1);
  return dir + "." + base + ".partial." + std::to_string (::getpid ()) + lowerExtension (path);
}

/** PCL's PCD reader crashes on some garbage; check the header's shape before handing the file to it. */
void
checkPcdHeader (const std::string &path)
{
  static const std::vector<std::string> keys{"VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH",
                                             "HEIGHT",  "VIEWPOINT", "POINTS", "DATA"};
  std::ifstream f (path, std::ios::binary);
  std::string line;
  bool has_xyz = false;
  double points = 0, point_bytes = 0;
  std::vector<double> sizes, counts;
  for (int n = 0; n < 32 && std::getline (f, line); ++n)
  {
    if (line.empty () || line[0] == '#')
      continue;
    std::istringstream ls (line);
    std::string key;
    ls >> key;
    if (std::find (keys.begin (), keys.end (), key) == keys.end ())
      throw ToolError (path + ": not a PCD file (unexpected header line " + std::to_string (n + 1) + ")");
    if (key == "FIELDS")
    {
      std::set<std::string> fields{std::istream_iterator<std::string> (ls), std::istream_iterator<std::string> ()};
      has_xyz = fields.count ("x") && fields.count ("y") && fields.count ("z");
    }
    if (key == "SIZE" || key == "COUNT" || key == "POINTS")
    {
      std::vector<double> v;
      std::string word;
      while (ls >> word)
      {
        char *end = nullptr;
        const double x = std::strtod (word.c_str (), &end);
        if (*end != '\0' || !(x >= 0) || !std::isfinite (x))
          throw ToolError (path + ": PCD header " + key + " holds '" + word + "', not a count");
        v.push_back (x);
      }
      (key == "SIZE" ? sizes : key == "COUNT" ? counts : v) = v;
      if (key == "POINTS" && !v.empty ())
        points = v[0];
    }
    if (key == "DATA")
    {
      if (!has_xyz)
        throw ToolError (path + ": the PCD file has no x y z fields");
      // The points the header claims must fit in the bytes that follow (binary: their size; ascii: at least two
      // characters a point), before PCL allocates for them.
      for (std::size_t i = 0; i < sizes.size (); ++i)
        point_bytes += sizes[i] * (i < counts.size () ? counts[i] : 1);
      std::string kind;
      ls >> kind;
      const std::streamoff here = f.tellg ();
      f.seekg (0, std::ios::end);
      const double remaining = double (f.tellg () - here);
      const double needed = kind == "ascii" ? 2 * points : kind == "binary" ? points * point_bytes : 0;
      if (needed > remaining)
        throw ToolError (path + ": the PCD header claims " + num (points) + " points, more than the file holds");
      return;
    }
  }
  throw ToolError (path + ": not a PCD file (no DATA line in the header)");
}

/** PCL's readers print their own multi-line diagnostics; the tools print one line of their own instead. */
struct QuietPcl
{
  pcl::console::VERBOSITY_LEVEL saved = pcl::console::getVerbosityLevel ();
  QuietPcl ()
  {
    if (saved < pcl::console::L_DEBUG)
    {
      pcl::console::setVerbosityLevel (pcl::console::L_ALWAYS);
      setVtkMessages (false);
    }
  }
  ~QuietPcl ()
  {
    pcl::console::setVerbosityLevel (saved);
    setVtkMessages (saved >= pcl::console::L_DEBUG);
  }
};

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

std::string
lowerExtension (const std::string &path)
{
  const auto dot = path.find_last_of ('.');
  const auto slash = path.find_last_of ('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
    return "";
  std::string e = path.substr (dot);
  std::transform (e.begin (), e.end (), e.begin (), [] (unsigned char c) { return std::tolower (c); });
  return e;
}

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

pcl::PointCloud<pcl::PointXYZ>::Ptr
loadPointCloud (const std::string &path)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  {
    std::ifstream probe (path);
    if (!probe)
      throw ToolError (path + ": cannot open for reading");
  }
  const std::string ext = lowerExtension (path);
  int rc = 0;
  QuietPcl quiet;
  if (ext == ".pcd")
  {
    checkPcdHeader (path);
    rc = pcl::io::loadPCDFile (path, *cloud);
  }
  else if (ext == ".ply")
    rc = pcl::io::loadPLYFile (path, *cloud);
  else if (ext == ".xyz" || ext == ".txt")
  {
    std::ifstream f (path);
    std::string line;
    std::size_t lineno = 0;
    while (std::getline (f, line))
    {
      ++lineno;
      const auto first = line.find_first_not_of (" \t\r");
      if (first == std::string::npos || line[first] == '#')
        continue;
      std::replace (line.begin (), line.end (), ',', ' ');
      // strtof, unlike operator>>, reads "nan" and "inf": those are reported as non-finite points later.
      float v[3];
      const char *c = line.c_str ();
      for (float &x : v)
      {
        char *end = nullptr;
        x = std::strtof (c, &end);
        if (end == c)
          throw ToolError (path + ": line " + std::to_string (lineno) + " is not 'x y z'");
        c = end;
      }
      cloud->push_back (pcl::PointXYZ (v[0], v[1], v[2]));
    }
  }
  else
    throw ToolError (path + ": unsupported point cloud format '" + ext + "' (use .pcd, .ply or .xyz)");
  if (rc < 0)
    throw ToolError (path + ": cannot parse as " + ext.substr (1) + " (corrupt or not a point cloud)");
  if (cloud->empty ())
    throw ToolError (path + ": the point cloud is empty");
  return cloud;
}

pcl::PolygonMesh
loadMesh (const std::string &path)
{
  if (!std::ifstream (path))
    throw ToolError (path + ": cannot open for reading");
  const std::string ext = lowerExtension (path);
  if (ext != ".ply" && ext != ".stl" && ext != ".obj" && ext != ".vtk")
    throw ToolError (path + ": unsupported mesh format '" + ext + "' (use .ply, .stl, .obj or .vtk)");
  checkMeshFile (path);
  pcl::PolygonMesh mesh;
  {
    QuietPcl quiet;
    if (pcl::io::loadPolygonFile (path, mesh) <= 0 && mesh.polygons.empty ())
      throw ToolError (path + ": cannot parse as a mesh (corrupt, or no faces)");
  }
  try
  {
    checkTriangleMesh (mesh);
  }
  catch (const std::exception &e)
  {
    throw ToolError (path + ": " + e.what ());
  }
  return mesh;
}

void
checkWritable (const std::string &path, const std::vector<std::string> &extensions)
{
  const std::string ext = lowerExtension (path);
  if (std::find (extensions.begin (), extensions.end (), ext) == extensions.end ())
  {
    std::string list;
    for (const auto &e : extensions)
      list += (list.empty () ? "" : ", ") + e;
    throw ToolError (path + ": unsupported output format '" + ext + "' (use " + list + ")");
  }
  struct stat st;
  if (::stat (path.c_str (), &st) == 0 && S_ISDIR (st.st_mode))
    throw ToolError (path + ": is a directory, not an output file");
  const std::string tmp = temporaryName (path);
  std::ofstream f (tmp);
  if (!f)
    throw ToolError (path + ": cannot write in folder '" + folderOf (path) + "'");
  f.close ();
  std::remove (tmp.c_str ());
}

namespace
{
/** Writes "SPACE=LPS" / "SPACE=RAS" where 3D Slicer's model reader looks for it. */
void
tagSpace (const std::string &file, const std::string &ext, const std::string &space)
{
  std::string upper = space;
  for (char &c : upper)
    c = char (std::toupper (static_cast<unsigned char> (c)));
  const std::string tag = "SPACE=" + upper;
  std::ifstream in (file, std::ios::binary);
  std::string data ((std::istreambuf_iterator<char> (in)), std::istreambuf_iterator<char> ());
  in.close ();
  if (ext == ".ply")
  {
    const std::size_t eol = data.find ('\n', data.find ("format "));
    if (eol == std::string::npos)
      throw ToolError (file + ": no PLY format line to tag");
    data.insert (eol + 1, "comment " + tag + "\n");
  }
  else if (ext == ".vtk")  // the title is the second line
  {
    const std::size_t a = data.find ('\n'), b = a == std::string::npos ? a : data.find ('\n', a + 1);
    if (b == std::string::npos)
      throw ToolError (file + ": no VTK title line to tag");
    data.replace (a + 1, b - a - 1, tag);
  }
  else if (ext == ".obj")
    data.insert (0, "# " + tag + "\n");
  else if (ext == ".stl" && data.size () >= 80)  // binary: the 80-byte header
  {
    std::string header = tag;
    header.resize (80, ' ');
    data.replace (0, 80, header);
  }
  std::ofstream out (file, std::ios::binary | std::ios::trunc);
  out.write (data.data (), std::streamsize (data.size ()));
  if (!out)
    throw ToolError (file + ": cannot write the SPACE tag");
}
} // namespace

void
saveMesh (const std::string &path, const pcl::PolygonMesh &mesh, const std::string &space)
{
  const std::string ext = lowerExtension (path);
  const std::string tmp = temporaryName (path);
  int rc = -1;
  if (ext == ".ply")
    rc = pcl::io::savePLYFileBinary (tmp, mesh);
  else if (ext == ".stl")
    rc = pcl::io::savePolygonFileSTL (tmp, mesh, true) ? 0 : -1;
  else if (ext == ".obj")
    rc = pcl::io::saveOBJFile (tmp, mesh);
  else if (ext == ".vtk")
    rc = pcl::io::saveVTKFile (tmp, mesh);
  else
    throw ToolError (path + ": unsupported mesh format '" + ext + "' (use .ply, .stl, .obj or .vtk)");
  if (rc < 0)
  {
    std::remove (tmp.c_str ());
    throw ToolError (path + ": writing the mesh failed");
  }
  if (!space.empty () && space != "none")
  {
    try
    {
      tagSpace (tmp, ext, space);
    }
    catch (...)
    {
      std::remove (tmp.c_str ());
      throw;
    }
  }
  if (std::rename (tmp.c_str (), path.c_str ()) != 0)
  {
    std::remove (tmp.c_str ());
    throw ToolError (path + ": cannot move the written file into place");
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
  const std::string tmp = temporaryName (path);
  {
    std::ofstream f (tmp);
    if (!f || !(f << text) || !(f.flush ()))
    {
      std::remove (tmp.c_str ());
      throw ToolError (path + ": cannot write");
    }
  }
  if (std::rename (tmp.c_str (), path.c_str ()) != 0)
  {
    std::remove (tmp.c_str ());
    throw ToolError (path + ": cannot move the written file into place");
  }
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
