// One description per option set: each option bound once to a member of the library's options struct, and from that
// one table the -h text (with the struct's defaults), the 3D Slicer description, the parsing and the -json settings.
#pragma once

#include "cli/tool_common.h"

#include <cmath>
#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace pcl_neural_sdf
{
namespace cli
{
template <typename Options>
class OptionTable
{
public:
  /** A number (int, double, std::size_t, std::uint64_t member): integer or real by the member's type, checked
    * against [minimum, maximum] before the tool runs. `set` (optional) replaces the plain assignment where the
    * library has a rule for it. `unset_by_default`: see OptionDoc. */
  template <typename T>
  OptionTable &number (const std::string &flag, T Options::*member, const std::string &help, double minimum,
                       double maximum, const std::string &json_key, bool unset_by_default = false,
                       std::function<void (Options &, T)> set = {})
  {
    Entry e;
    e.json_key = json_key;
    e.doc = [=] (const Options &d) {
      return std::is_integral<T>::value
                 ? integerOption (flag, double (d.*member), help, minimum, maximum, unset_by_default)
                 : numberOption (flag, double (d.*member), help, minimum, maximum, unset_by_default);
    };
    e.parse = [=] (const CommandLine &args, Options &o) {
      T v = o.*member;
      args.get (flag, v);
      if (!args.has (flag))
        return;
      if (set)
        set (o, v);
      else
        o.*member = v;
    };
    if (!json_key.empty ())
      e.json = [=] (Json &j, const Options &o) { setJson (j, json_key, o.*member); };
    entries_.push_back (std::move (e));
    return *this;
  }

  /** A text value (a device name, a path). */
  OptionTable &text (const std::string &flag, std::string Options::*member, const std::string &help,
                     const std::string &json_key)
  {
    Entry e;
    e.json_key = json_key;
    e.doc = [=] (const Options &d) { return OptionDoc{flag, true, d.*member, help}; };
    e.parse = [=] (const CommandLine &args, Options &o) { args.get (flag, o.*member); };
    if (!json_key.empty ())
      e.json = [=] (Json &j, const Options &o) { j.set (json_key, o.*member); };
    entries_.push_back (std::move (e));
    return *this;
  }

  /** One of named values of an enum (or any comparable) member. */
  template <typename E>
  OptionTable &choice (const std::string &flag, E Options::*member, const std::string &help,
                       const std::vector<std::pair<std::string, E>> &values, const std::string &json_key,
                       bool unset_by_default = false)
  {
    auto name = [values] (E v) {
      for (const auto &nv : values)
        if (nv.second == v)
          return nv.first;
      return std::string ("?");
    };
    std::vector<std::string> names;
    for (const auto &nv : values)
      names.push_back (nv.first);
    Entry e;
    e.json_key = json_key;
    e.doc = [=] (const Options &d) { return choiceOption (flag, name (d.*member), help, names, unset_by_default); };
    e.parse = [=] (const CommandLine &args, Options &o) {
      std::string word = name (o.*member);
      args.get (flag, word);
      for (const auto &nv : values)
        if (nv.first == word)
        {
          o.*member = nv.second;
          return;
        }
      std::string all;
      for (std::size_t i = 0; i < names.size (); ++i)
        all += (i ? " | " : "") + names[i];
      throw ToolError ("option " + flag + ": use " + all + ", not '" + word + "'");
    };
    if (!json_key.empty ())
      e.json = [=] (Json &j, const Options &o) { j.set (json_key, name (o.*member)); };
    entries_.push_back (std::move (e));
    return *this;
  }

  /** A switch that sets a bool member to `value` when given; its help's default says whether the default struct
    * already has that value. */
  OptionTable &flag (const std::string &flag, bool Options::*member, bool value, const std::string &help,
                     const std::string &json_key = "")
  {
    Entry e;
    e.json_key = json_key;
    e.doc = [=] (const Options &d) { return OptionDoc{flag, false, d.*member == value ? "on" : "off", help}; };
    e.parse = [=] (const CommandLine &args, Options &o) {
      if (args.has (flag))
        o.*member = value;
    };
    if (!json_key.empty ())
      e.json = [=] (Json &j, const Options &o) { j.set (json_key, o.*member); };
    entries_.push_back (std::move (e));
    return *this;
  }

  /** A comma-separated list of numbers ("1,2.5,3"); integral element types take whole numbers within ±10⁹. Empty
    * (not given): the member keeps its value. */
  template <typename T>
  OptionTable &list (const std::string &flag, std::vector<T> Options::*member, const std::string &help)
  {
    Entry e;
    e.doc = [=] (const Options &) { return OptionDoc{flag, true, "", help}; };
    e.parse = [=] (const CommandLine &args, Options &o) {
      std::string text;
      args.get (flag, text);
      if (text.empty ())
        return;
      std::vector<T> values;
      for (double v : numberList (text, flag))
      {
        if (std::is_integral<T>::value && (!(std::abs (v) <= 1e9) || v != std::floor (v)))
          throw ToolError ("option " + flag + ": " + num (v) + " is not a whole number within +-1e9");
        values.push_back (T (v));
      }
      o.*member = values;
    };
    entries_.push_back (std::move (e));
    return *this;
  }

  /** An option whose value needs its own parsing (a list, a vector): its doc as written, and how it sets `o`. */
  OptionTable &custom (const OptionDoc &doc, std::function<void (const CommandLine &, Options &)> parse)
  {
    Entry e;
    e.doc = [doc] (const Options &) { return doc; };
    e.parse = std::move (parse);
    entries_.push_back (std::move (e));
    return *this;
  }

  /** Every entry of `sub`, bound to the options struct `part` inside this one (a tool's options holding the library's). */
  template <typename Part>
  OptionTable &nested (Part Options::*part, const OptionTable<Part> &sub)
  {
    for (const auto &se : sub.entries_)
    {
      Entry e;
      e.json_key = se.json_key;
      if (se.doc)
        e.doc = [part, d = se.doc] (const Options &o) { return d (o.*part); };
      if (se.parse)
        e.parse = [part, p = se.parse] (const CommandLine &a, Options &o) { p (a, o.*part); };
      if (se.json)
        e.json = [part, js = se.json] (Json &j, const Options &o) { js (j, o.*part); };
      entries_.push_back (std::move (e));
    }
    return *this;
  }

  /** A setting written to -json that has no option of its own (set by a preset or by another option). */
  template <typename T>
  OptionTable &reported (const std::string &json_key, T Options::*member)
  {
    Entry e;
    e.json_key = json_key;
    e.json = [=] (Json &j, const Options &o) { setJson (j, json_key, o.*member); };
    entries_.push_back (std::move (e));
    return *this;
  }

  /** Every option's doc, defaults taken from `defaults`. */
  std::vector<OptionDoc> docs (const Options &defaults) const
  {
    std::vector<OptionDoc> d;
    for (const auto &e : entries_)
      if (e.doc)
        d.push_back (e.doc (defaults));
    return d;
  }
  /** Applies every given option to `o`, in the table's order. */
  void parse (const CommandLine &args, Options &o) const
  {
    for (const auto &e : entries_)
      if (e.parse)
        e.parse (args, o);
  }
  /** Every setting with a JSON key. */
  void addJson (Json &j, const Options &o) const
  {
    for (const auto &e : entries_)
      if (e.json)
        e.json (j, o);
  }

private:
  template <typename>
  friend class OptionTable;
  struct Entry
  {
    std::string json_key;
    std::function<OptionDoc (const Options &)> doc;
    std::function<void (const CommandLine &, Options &)> parse;
    std::function<void (Json &, const Options &)> json;
  };
  template <typename T>
  static void setJson (Json &j, const std::string &key, T v)
  {
    if constexpr (std::is_same<T, bool>::value)
      j.set (key, v);
    else if constexpr (std::is_floating_point<T>::value)
      j.set (key, double (v));
    else
      j.set (key, static_cast<long> (v));
  }
  std::vector<Entry> entries_;
};
} // namespace cli
} // namespace pcl_neural_sdf
