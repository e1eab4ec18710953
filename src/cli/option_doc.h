// What an option is (its doc: name, default, help, type, range) and what a tool is (its help, its arguments), from which
// -h, the value checks and the 3D Slicer CLI-module description (--xml) come.
#pragma once

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
namespace cli
{
/** A user-facing error: main() prints "tool: error: <what>" and exits non-zero. */
struct ToolError : std::runtime_error
{
  using std::runtime_error::runtime_error;
};

/** What an option's value is: checked when the tool starts (one-line error naming the option) and declared in the
  * 3D Slicer description (--xml). */
enum class ValueType
{
  text,     ///< anything (paths, lists); the tool checks it
  integer,  ///< a whole number within [minimum, maximum]
  number,   ///< a finite number within [minimum, maximum]
  choice    ///< one of `choices`
};

struct OptionDoc
{
  std::string name;
  bool takes_value;
  std::string default_value;
  std::string help;
  ValueType type = ValueType::text;
  double minimum = -std::numeric_limits<double>::infinity ();
  double maximum = std::numeric_limits<double>::infinity ();
  std::vector<std::string> choices = {};
  /** Slicer passes every value it shows; an option whose default depends on others (a preset's learner settings,
    * union-only options) is declared to Slicer as an empty string, which Slicer leaves out, so the tool decides. */
  bool unset_by_default = false;
};

/** A number as the help prints defaults (shortest form: 0.005, 15000). */
std::string num (double v);

/** Builders for typed options (the help's [default] is the value as printed). */
OptionDoc integerOption (const std::string &name, double default_value, const std::string &help, double minimum,
                         double maximum, bool unset_by_default = false);
OptionDoc numberOption (const std::string &name, double default_value, const std::string &help, double minimum,
                        double maximum, bool unset_by_default = false);
OptionDoc choiceOption (const std::string &name, const std::string &default_value, const std::string &help,
                        const std::vector<std::string> &choices, bool unset_by_default = false);

/** Checks every given option's value (`arguments`, the program first) against its doc (integer, number, range,
  * choice): throws ToolError naming the option, the value and what it must be. */
void checkOptionValues (const std::vector<std::string> &arguments, const std::vector<OptionDoc> &docs);

/** The -space option of the tools that write models. */
OptionDoc spaceOptionDoc ();

/** A positional argument, as 3D Slicer declares it (an index parameter). */
struct ArgumentDoc
{
  std::string name, label, description;
  std::string tag;         ///< the Slicer element: file, geometry, table
  bool output = false;     ///< channel output (else input)
  std::string extensions;  ///< fileExtensions, the first is what Slicer writes or reads: ".vtk,.ply"
};

/** What -h prints: `about`, then "Usage: <program> <line>" for each usage line, `notes` (if any), then every option
  * with its default. With a `slicer_category`, --xml prints the 3D Slicer CLI-module description generated from the
  * same options and `arguments`. */
struct ToolHelp
{
  std::string about;
  std::vector<std::string> usage;
  std::string notes;
  std::vector<OptionDoc> options;
  std::string slicer_category = {};  ///< e.g. "Ultrasound.Surface reconstruction"; empty: no --xml
  std::string slicer_title = {};
  std::vector<ArgumentDoc> arguments = {};
};

/** The 3D Slicer CLI-module XML (SlicerExecutionModel's ModuleDescription) of a tool: index parameters from
  * `help.arguments`, one parameter per option (boolean, integer, double, string-enumeration, string), with label,
  * description, default, longflag (the option without its dash) and constraints where both bounds are finite. */
std::string slicerModuleXml (const ToolHelp &help);
} // namespace cli
} // namespace pcl_neural_sdf
