// What an option and a tool are (option_doc.h): the typed value checks, the builders of typed docs, and the 3D Slicer
// CLI-module description (--xml) generated from the same docs as -h.
#include "cli/option_doc.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace pcl_neural_sdf
{
namespace cli
{
namespace
{
std::string
escapeXml (const std::string &s)
{
  std::string o;
  for (char c : s)
    switch (c)
    {
    case '&': o += "&amp;"; break;
    case '<': o += "&lt;"; break;
    case '>': o += "&gt;"; break;
    case '"': o += "&quot;"; break;
    default: o += c;
    }
  return o;
}

std::string
element (const std::string &tag, const std::string &text)
{
  return "<" + tag + ">" + escapeXml (text) + "</" + tag + ">";
}

/** "-queries_per_point" → "Queries per point". */
std::string
labelOf (const std::string &name)
{
  std::string l = name.substr (name.find_first_not_of ('-'));
  for (char &c : l)
    if (c == '_')
      c = ' ';
  if (!l.empty ())
    l[0] = char (std::toupper (static_cast<unsigned char> (l[0])));
  return l;
}

bool
finite (double v)
{
  return std::isfinite (v);
}

/** A spin-box step a tenth of the default's order of magnitude (0.5 → 0.05), 0.01 for a zero default. */
double
stepOf (const OptionDoc &d)
{
  const double v = std::fabs (std::strtod (d.default_value.c_str (), nullptr));
  return v > 0 ? std::pow (10.0, std::floor (std::log10 (v)) - 1) : 0.01;
}

std::string
bounds (const OptionDoc &d)
{
  std::ostringstream s;
  if (finite (d.minimum) && finite (d.maximum))
    s << "in [" << num (d.minimum) << ", " << num (d.maximum) << "]";
  else if (finite (d.minimum))
    s << ">= " << num (d.minimum);
  else if (finite (d.maximum))
    s << "<= " << num (d.maximum);
  return s.str ();
}
} // namespace

std::string
num (double v)
{
  std::ostringstream o;
  o << v;
  return o.str ();
}

OptionDoc
integerOption (const std::string &name, double default_value, const std::string &help, double minimum, double maximum,
               bool unset_by_default)
{
  return {name, true, num (default_value), help, ValueType::integer, minimum, maximum, {}, unset_by_default};
}

OptionDoc
numberOption (const std::string &name, double default_value, const std::string &help, double minimum, double maximum,
              bool unset_by_default)
{
  return {name, true, num (default_value), help, ValueType::number, minimum, maximum, {}, unset_by_default};
}

OptionDoc
choiceOption (const std::string &name, const std::string &default_value, const std::string &help,
              const std::vector<std::string> &choices, bool unset_by_default)
{
  return {name, true, default_value, help, ValueType::choice, -std::numeric_limits<double>::infinity (),
          std::numeric_limits<double>::infinity (), choices, unset_by_default};
}

OptionDoc
spaceOptionDoc ()
{
  return choiceOption ("-space", "none",
                       "tag written models with the frame their coordinates are in, for 3D Slicer: lps | ras (the "
                       "coordinates are not changed; untagged models are read by Slicer as LPS)",
                       {"none", "lps", "ras"});
}

void
checkOptionValues (const std::vector<std::string> &argv, const std::vector<OptionDoc> &docs)
{
  for (std::size_t i = 1; i + 1 < argv.size (); ++i)
    for (const auto &d : docs)
    {
      if (!d.takes_value || argv[i] != d.name || d.type == ValueType::text)
        continue;
      const std::string v = argv[i + 1];
      if (d.type == ValueType::choice)
      {
        bool ok = false;
        std::string list;
        for (const auto &c : d.choices)
        {
          ok = ok || v == c;
          list += (list.empty () ? "" : " | ") + c;
        }
        if (!ok)
          throw ToolError ("option " + d.name + ": use " + list + ", not '" + v + "'");
        continue;
      }
      char *end = nullptr;
      errno = 0;
      const double x = std::strtod (v.c_str (), &end);
      const bool parsed = !v.empty () && end && *end == '\0' && errno == 0 && std::isfinite (x);
      const bool whole = parsed && x == std::floor (x);
      if (!parsed || (d.type == ValueType::integer && !whole))
        throw ToolError ("option " + d.name + ": '" + v + "' is not " +
                         (d.type == ValueType::integer ? "a whole number" : "a finite number"));
      if (x < d.minimum || x > d.maximum)
        throw ToolError ("option " + d.name + ": " + v + " is out of range (" + bounds (d) + ")");
    }
}

std::string
slicerModuleXml (const ToolHelp &help)
{
  std::ostringstream x;
  const std::string about = help.about.substr (0, help.about.find ('\n'));
  x << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<executable>\n"
    << "  " << element ("category", help.slicer_category) << "\n"
    << "  " << element ("title", help.slicer_title) << "\n"
    << "  " << element ("description", help.about) << "\n"
    << "  " << element ("version", "0.1") << "\n"
    << "  " << element ("documentation-url", "") << "\n"  // no public page yet: README.md of the build
    << "  " << element ("license", "BSD-3-Clause") << "\n"
    << "  " << element ("contributor", "pcl_neural_sdf developers") << "\n";
  if (!help.arguments.empty ())
  {
    x << "  <parameters>\n    " << element ("label", "Inputs and outputs") << "\n    "
      << element ("description", about) << "\n";
    for (std::size_t i = 0; i < help.arguments.size (); ++i)
    {
      const ArgumentDoc &a = help.arguments[i];
      x << "    <" << a.tag;
      if (a.tag == "geometry")
        x << " type=\"model\"";
      if (!a.extensions.empty ())
        x << " fileExtensions=\"" << escapeXml (a.extensions) << "\"";
      x << ">" << element ("name", a.name) << element ("label", a.label) << element ("description", a.description)
        << element ("channel", a.output ? "output" : "input") << element ("index", std::to_string (i)) << "</" << a.tag
        << ">\n";
    }
    x << "  </parameters>\n";
  }
  x << "  <parameters>\n    " << element ("label", "Options") << "\n    "
    << element ("description", "The options of " + help.slicer_title + "; -h prints the same list.") << "\n";
  for (const auto &d : help.options)
  {
    if (d.name == "-h")
      continue;
    const std::string flag = d.name.substr (1);
    std::string tag = "string", value = d.default_value;
    std::string description = d.help;
    if (!d.takes_value)
      tag = "boolean", value = "false";
    else if (d.unset_by_default)
      description += " (empty: left to the tool" + (d.default_value.empty () ? std::string () : ", -h shows " + d.default_value) + ")",
          value = "";
    else if (d.type == ValueType::integer)
      tag = "integer";
    else if (d.type == ValueType::number)
      tag = "double";
    else if (d.type == ValueType::choice)
    {
      tag = "string-enumeration";
      bool listed = false;
      for (const auto &c : d.choices)
        listed = listed || c == value;
      if (!listed && !d.choices.empty ())
        value = d.choices.front ();
    }
    if (d.takes_value && d.type != ValueType::text && d.type != ValueType::choice && !bounds (d).empty ())
      description += " (" + bounds (d) + ")";
    x << "    <" << tag << ">" << element ("name", flag) << element ("longflag", flag) << element ("label", labelOf (d.name))
      << element ("description", description) << element ("default", value);
    if (tag == "string-enumeration")
      for (const auto &c : d.choices)
        x << element ("element", c);
    if ((tag == "integer" || tag == "double") && finite (d.minimum) && finite (d.maximum))
      x << "<constraints>" << element ("minimum", num (d.minimum)) << element ("maximum", num (d.maximum))
        << element ("step", tag == "integer" ? "1" : num (stepOf (d))) << "</constraints>";
    x << "</" << tag << ">\n";
  }
  x << "  </parameters>\n</executable>\n";
  return x.str ();
}

} // namespace cli
} // namespace pcl_neural_sdf
