#include <pcl_neural_sdf/io/printable.h>

#include <cctype>

namespace pcl_neural_sdf
{
std::string
printable (const std::string &bytes, std::size_t max)
{
  std::string s = bytes.substr (0, max);
  for (char &c : s)
    if (!std::isprint (static_cast<unsigned char> (c)))
      c = '?';
  return s;
}
} // namespace pcl_neural_sdf
