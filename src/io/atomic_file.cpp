#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/file_read.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <sys/stat.h>
#include <unistd.h>

namespace pcl_neural_sdf
{
namespace
{
std::string
folderOf (const std::string &path)
{
  const auto slash = path.find_last_of ('/');
  return slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr (0, slash));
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

std::string
temporaryName (const std::string &path)
{
  const auto slash = path.find_last_of ('/');
  const std::string dir = slash == std::string::npos ? "" : path.substr (0, slash + 1);
  const std::string base = slash == std::string::npos ? path : path.substr (slash + 1);
  const std::string tail = ".partial." + std::to_string (::getpid ()) + lowerExtension (path);
  // Within NAME_MAX (255 bytes): a valid 244-character output name must not fail for its hidden temporary's length.
  const std::size_t room = 255 - 1 - tail.size ();
  return dir + "." + (base.size () > room ? base.substr (0, room) : base) + tail;
}

void
writeAtomically (const std::string &path, const std::function<bool (const std::string &temporary)> &write)
{
  if (isInputOfThisRun (path))
    throw std::runtime_error (path + ": is one of this run's inputs: not overwritten (write the output elsewhere)");
  const std::string tmp = temporaryName (path);
  bool ok = false;
  try
  {
    ok = write (tmp);
  }
  catch (...)
  {
    std::remove (tmp.c_str ());
    throw;
  }
  if (!ok)
  {
    std::remove (tmp.c_str ());
    throw std::runtime_error (path + ": cannot write");
  }
  if (std::rename (tmp.c_str (), path.c_str ()) != 0)
  {
    std::remove (tmp.c_str ());
    throw std::runtime_error (path + ": cannot move the written file into place");
  }
}

void
writeFileAtomically (const std::string &path, const std::string &bytes)
{
  writeAtomically (path, [&] (const std::string &tmp) {
    std::ofstream f (tmp, std::ios::binary);
    return f && f.write (bytes.data (), std::streamsize (bytes.size ())) && f.flush ();
  });
}

void
checkWritable (const std::string &path, const std::vector<std::string> &extensions)
{
  struct stat st;
  if (::stat (path.c_str (), &st) == 0 && S_ISDIR (st.st_mode))  // first: a folder has no extension to complain about
    throw std::runtime_error (path + ": is a directory, not an output file");
  const std::string ext = lowerExtension (path);
  if (!extensions.empty () && std::find (extensions.begin (), extensions.end (), ext) == extensions.end ())
  {
    std::string list;
    for (const auto &e : extensions)
      list += (list.empty () ? "" : ", ") + e;
    throw std::runtime_error (path + ": unsupported output format '" + ext + "' (use " + list + ")");
  }
  const std::string tmp = temporaryName (path);
  std::ofstream f (tmp);
  if (!f)
    throw std::runtime_error (path + ": cannot write in folder '" + folderOf (path) + "'");
  f.close ();
  std::remove (tmp.c_str ());
}
} // namespace pcl_neural_sdf
