#include "io/printable.h"

#include <cstdio>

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

std::string
printableWord (const char *p, const char *end, std::size_t max)
{
  while (p < end && std::isspace (static_cast<unsigned char> (*p)))
    ++p;
  std::string token;
  for (; p < end && token.size () < max && !std::isspace (static_cast<unsigned char> (*p)); ++p)
    token += std::isprint (static_cast<unsigned char> (*p)) ? *p : '?';
  return token;
}
std::string
printableNumber (double v)
{
  char buf[32];
  std::snprintf (buf, sizeof buf, "%.3g", v);
  return buf;
}
} // namespace pcl_neural_sdf
