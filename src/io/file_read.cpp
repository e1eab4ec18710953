#include <pcl_neural_sdf/io/file_read.h>

#include <fstream>
#include <iterator>
#include <stdexcept>
#include <sys/stat.h>

namespace pcl_neural_sdf
{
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
