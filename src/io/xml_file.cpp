#include "io/xml_file.h"
#include <pcl_neural_sdf/io/file_read.h>
#include "io/sequence_format.h"

#include <boost/property_tree/xml_parser.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace detail
{
namespace
{
/** The deepest element nesting of `text`, scanned as the XML parser reads it: comments, CDATA, processing
  * instructions and declarations skipped, quoted attribute values inside a tag skipped (a value holding "/>" or ">"
  * must not hide an opening tag). Malformed text ends the scan; the parser then reports it. */
int
xmlNestingDepth (const std::string &text)
{
  int depth = 0, deepest = 0;
  std::size_t i = text.find ('<');
  while (i != std::string::npos && i + 1 < text.size ())
  {
    std::size_t end;
    if (text.compare (i, 4, "<!--") == 0)
      end = text.find ("-->", i + 4);
    else if (text.compare (i, 9, "<![CDATA[") == 0)
      end = text.find ("]]>", i + 9);
    else if (text[i + 1] == '?')
      end = text.find ("?>", i + 2);
    else
    {
      char quote = 0;
      for (end = i + 1; end < text.size (); ++end)
      {
        const char c = text[end];
        if (quote)
          quote = c == quote ? 0 : quote;
        else if (c == '"' || c == '\'')
          quote = c;
        else if (c == '>')
          break;
      }
      if (end >= text.size ())
        break;
      if (text[i + 1] == '/')
        --depth;
      else if (text[i + 1] != '!' && text[end - 1] != '/')
        deepest = std::max (deepest, ++depth);
    }
    if (end == std::string::npos)
      break;
    i = text.find ('<', end + 1);
  }
  return deepest;
}
} // namespace

boost::property_tree::ptree
readXmlFile (const std::string &path)
{
  namespace pt = boost::property_tree;
  // Boost's parser recurses once per element: a file nested thousands deep overflows the stack. PLUS files are a
  // few levels deep; the nesting is counted before parsing (tags opened minus closed, comments and <? ?> skipped).
  constexpr int kMaxDepth = 256;
  constexpr std::streamoff kMaxBytes = std::streamoff (1) << 30;
  if (regularFileSize (path) > std::uint64_t (kMaxBytes))
    fail (path, "larger than 1 GiB, not a PLUS XML file");
  const std::string text = readWholeFile (path);
  if (xmlNestingDepth (text) > kMaxDepth)
    fail (path, "cannot parse XML: nested deeper than " + std::to_string (kMaxDepth) + " elements");
  pt::ptree tree;
  try
  {
    std::istringstream s (text);
    pt::read_xml (s, tree);
  }
  catch (const pt::xml_parser_error &e)
  {
    fail (path, std::string ("cannot parse XML: ") + e.message () + " (line " + std::to_string (e.line ()) + ")");
  }
  return tree;
}
} // namespace detail
} // namespace pcl_neural_sdf
