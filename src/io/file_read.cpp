#include <pcl_neural_sdf/io/file_read.h>

#include <fstream>
#include <iterator>
#include <mutex>
#include <set>
#include <stdexcept>
#include <sys/stat.h>
#include <utility>

namespace pcl_neural_sdf
{
namespace
{
/** Every file this process has read (device, inode): an output must not replace one of them. */
struct FilesRead
{
  std::mutex lock;
  std::set<std::pair<dev_t, ino_t>> files;
};

FilesRead &
filesRead ()
{
  static FilesRead f;
  return f;
}
} // namespace

bool
isInputOfThisRun (const std::string &path)
{
  struct stat st;
  if (::stat (path.c_str (), &st) != 0)
    return false;
  FilesRead &f = filesRead ();
  std::lock_guard<std::mutex> guard (f.lock);
  return f.files.count ({st.st_dev, st.st_ino}) > 0;
}

void
failReading (const std::string &path, const std::string &what)
{
  throw std::runtime_error (path + ": " + what);
}

std::uint64_t
regularFileSize (const std::string &path)
{
  struct stat st;
  if (::stat (path.c_str (), &st) != 0)
    throw std::runtime_error (path + ": cannot open for reading");
  if (!S_ISREG (st.st_mode))
    throw std::runtime_error (path + ": not a regular file (a directory?)");
  FilesRead &f = filesRead ();
  std::lock_guard<std::mutex> guard (f.lock);
  f.files.insert ({st.st_dev, st.st_ino});
  return std::uint64_t (st.st_size);
}

std::string
readWholeFile (const std::string &path, std::uint64_t max_bytes)
{
  const std::uint64_t size = regularFileSize (path);
  if (size > max_bytes)
    throw std::runtime_error (path + ": larger than " + std::to_string (max_bytes) + " bytes");
  std::ifstream f (path, std::ios::binary);
  if (!f)
    throw std::runtime_error (path + ": cannot open for reading");
  return std::string ((std::istreambuf_iterator<char> (f)), std::istreambuf_iterator<char> ());
}
} // namespace pcl_neural_sdf
