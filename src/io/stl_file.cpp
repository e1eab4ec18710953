#include "io/stl_file.h"
#include "io/poly_data_file.h"
#include <pcl_neural_sdf/io/file_read.h>
#include "io/printable.h"

#include <vtkSTLReader.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
void
checkStlFile (const std::string &path)
{
  const std::uint64_t size = regularFileSize (path);
  std::ifstream f (path, std::ios::binary);
  char head[256] = {0};
  f.read (head, sizeof head);
  const std::size_t got = std::size_t (f.gcount ());
  // ASCII or binary as VTK's reader decides it (vtksys::SystemTools::DetectFileType: 5 % or more of the first 256
  // bytes outside printable ASCII, tab, CR and LF is binary), whatever the file starts with: a "solid" header with
  // binary bytes after it is read as binary, with the triangle count of bytes 80-83.
  std::size_t text = 0;
  for (std::size_t i = 0; i < got; ++i)
  {
    const unsigned char c = static_cast<unsigned char> (head[i]);
    text += c == '\n' || c == '\r' || c == '\t' || (c >= 0x20 && c <= 0x7f);
  }
  if (got == 0)
    failReading (path, "empty STL file");
  if (double (got - text) / double (got) < 0.05)
    return;  // ASCII: VTK's reader parses words and stops at the end
  if (size < 84)
    failReading (path, "truncated STL (" + std::to_string (size) + " bytes, a binary STL has at least 84)");
  std::uint32_t n = 0;
  std::memcpy (&n, head + 80, 4);
  if (84 + 50 * std::uint64_t (n) != size)
    failReading (path, "binary STL claims " + std::to_string (n) + " triangles, the file holds " + std::to_string ((size - 84) / 50) +
                    (((size - 84) % 50) ? " and a partial one" : ""));
}

vtkSmartPointer<vtkPolyData>
readStlFile (const std::string &path)
{
  checkStlFile (path);
  return readWithVtk<vtkSTLReader> (path);
}
} // namespace detail
} // namespace pcl_neural_sdf
