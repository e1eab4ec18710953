// The command-line kit: arguments read once against the option docs, tables bound to options structs.
#include "cli/option_table.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

using namespace pcl_neural_sdf::cli;

namespace
{
struct Inner
{
  int count = 3;
  bool verbose = false;
};

struct Outer
{
  double scale = 1.5;
  std::string name = "none", mode = "fast";
  std::vector<int> ids;
  Inner inner;
};

const OptionTable<Outer> &
table ()
{
  static const OptionTable<Outer> t = [] {
    OptionTable<Inner> inner;
    inner.number ("-count", &Inner::count, "how many", 1, 10, "count").flag ("-verbose", &Inner::verbose, true, "talk");
    OptionTable<Outer> t;
    t.number ("-scale", &Outer::scale, "a scale", 0, 100, "scale")
        .text ("-name", &Outer::name, "a name", "name")
        .choice ("-mode", &Outer::mode, "fast | slow", {{"fast", "fast"}, {"slow", "slow"}}, "mode")
        .list ("-ids", &Outer::ids, "numbers")
        .nested (&Outer::inner, inner);
    return t;
  }();
  return t;
}

/** The message of what building the command line (and parsing it into an Outer) throws; empty when nothing throws. */
std::string
errorOf (const std::vector<std::string> &args, Outer *out = nullptr)
{
  try
  {
    const CommandLine c (args, table ().docs (Outer ()));
    Outer o;
    table ().parse (c, o);
    if (out)
      *out = o;
  }
  catch (const ToolError &e)
  {
    return e.what ();
  }
  return "";
}
} // namespace

TEST (CommandLine, ValuesAreTypedAndTheRestIsPositional)
{
  const auto docs = table ().docs (Outer ());
  const CommandLine c ({"tool", "in.ply", "-name", "a b", "-scale", "0.75e2", "out.ply", "-verbose"}, docs);
  EXPECT_EQ (c.positional (), (std::vector<std::string>{"in.ply", "out.ply"}));
  EXPECT_TRUE (c.has ("-verbose"));
  EXPECT_FALSE (c.has ("-count"));
  double scale = 0;
  c.get ("-scale", scale);
  EXPECT_EQ (scale, 75);
  std::string name;
  c.get ("-name", name);
  EXPECT_EQ (name, "a b");
  int untouched = 42;
  c.get ("-count", untouched);
  EXPECT_EQ (untouched, 42);
  int bad = 0;
  EXPECT_THROW (c.get ("-name", bad), ToolError);
  EXPECT_EQ (CommandLine ({"tool", "-5"}, docs).positional (), (std::vector<std::string>{"-5"}));  // a number
}

TEST (CommandLine, UnknownOptionsAndBadValuesAreOneLineErrorsNamingTheOption)
{
  EXPECT_EQ (errorOf ({"tool", "-scal", "2"}), "unknown option '-scal' (see -h)");
  EXPECT_EQ (errorOf ({"tool", "-scale", "200"}), "option -scale: 200 is out of range (in [0, 100])");
  EXPECT_EQ (errorOf ({"tool", "-count", "2.5"}), "option -count: '2.5' is not a whole number");
  EXPECT_EQ (errorOf ({"tool", "-mode", "medium"}), "option -mode: use fast | slow, not 'medium'");
  EXPECT_EQ (errorOf ({"tool", "-ids", "1,x"}), "option -ids: 'x' is not a number");
  EXPECT_EQ (errorOf ({"tool", "-ids", "1,2.5"}), "option -ids: 2.5 is not a whole number within +-1e9");
  EXPECT_EQ (errorOf ({"tool", "-name"}), "option -name needs a value");
  // Given twice, which value is meant is a guess; an empty value is a missing one (-json '' wrote nothing).
  EXPECT_EQ (errorOf ({"tool", "-scale", "2", "in.ply", "-scale", "3"}), "option -scale given twice: give it once");
  EXPECT_EQ (errorOf ({"tool", "-verbose", "-verbose"}), "option -verbose given twice: give it once");
  EXPECT_EQ (errorOf ({"tool", "-name", ""}), "option -name needs a value, not an empty one");
}

TEST (OptionTable, ParsesIntoNestedStructsAndDocsAndJsonFollowTheMembers)
{
  Outer o;
  ASSERT_EQ (errorOf ({"tool", "-count", "7", "-verbose", "-mode", "slow", "-ids", "4,5", "-scale", "3"}, &o), "");
  EXPECT_EQ (o.inner.count, 7);
  EXPECT_TRUE (o.inner.verbose);
  EXPECT_EQ (o.mode, "slow");
  EXPECT_EQ (o.ids, (std::vector<int>{4, 5}));
  EXPECT_EQ (o.scale, 3);
  EXPECT_EQ (o.name, "none");  // not given: the struct's default

  Outer defaults;
  defaults.inner.count = 9;
  const auto docs = table ().docs (defaults);
  ASSERT_EQ (docs.size (), 6u);
  EXPECT_EQ (docs[4].name, "-count");
  EXPECT_EQ (docs[4].default_value, "9");  // defaults come from the struct given
  EXPECT_EQ (docs[4].type, ValueType::integer);
  EXPECT_EQ (docs[2].choices, (std::vector<std::string>{"fast", "slow"}));

  pcl_neural_sdf::Json j;
  table ().addJson (j, o);
  const std::string s = j.str ();
  EXPECT_NE (s.find ("\"count\": 7"), std::string::npos) << s;
  EXPECT_NE (s.find ("\"mode\": \"slow\""), std::string::npos) << s;
  EXPECT_EQ (s.find ("verbose"), std::string::npos) << s;  // no JSON key given
}
