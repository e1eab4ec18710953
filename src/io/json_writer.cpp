#include <pcl_neural_sdf/io/json_writer.h>

#include <cmath>
#include <iomanip>
#include <sstream>

namespace pcl_neural_sdf
{
namespace
{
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

} // namespace pcl_neural_sdf
