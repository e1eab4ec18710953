// File bytes and numbers quoted in error messages.
#pragma once

#include <cstddef>
#include <string>

namespace pcl_neural_sdf
{
/** `bytes` for an error message: at most `max` characters, control and non-ASCII bytes as '?', so a garbage file
  * never reaches the terminal raw. */
std::string printable (const std::string &bytes, std::size_t max = 24);

/** The word at `p` (leading blanks skipped, up to `max` characters, ending at a blank or `end`) as printable(). */
std::string printableWord (const char *p, const char *end, std::size_t max = 12);

/** A number of any size for a message, 3 significant digits ("1e+30", "36.9"): never an overflowed integer. */
std::string printableNumber (double v);
} // namespace pcl_neural_sdf
