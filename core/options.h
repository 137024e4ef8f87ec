#pragma once

// Options structs and the one field list that drives them (docs/style.md "Options").
//
//   struct RobustTriangulationOptions {
//     double sigma_m = 0.02;  // spread of the pairwise-median weights, metres
//     void Check() const { Fields().Check(*this); }
//     static const OptionFields<RobustTriangulationOptions>& Fields();
//   };
//
//   const OptionFields<RobustTriangulationOptions>& RobustTriangulationOptions::Fields() {
//     static const auto* f = &(*new OptionFields<RobustTriangulationOptions>(
//         "RobustTriangulationOptions"))
//         .Add("sigma_m", &RobustTriangulationOptions::sigma_m, "m",
//              "spread of the pairwise-median weights", Rule::Positive());
//     return *f;
//   }
//
// The same list parses a ConfigNode (unknown keys and wrong types are errors
// with file:line), dumps the effective config, checks the rules
// ("RobustTriangulationOptions::sigma_m = -1. Violated constraint: sigma_m > 0")
// and describes the options for `handbench list` and docs/yaml_reference.md.

#include <charconv>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <variant>
#include <vector>

#include "core/config.h"
#include "core/error.h"

namespace hb {

// A constraint on one field. Numeric rules apply to each element of a vector.
struct Rule {
  enum class Kind { kNone, kRange, kOneOf, kNonEmpty };
  Kind kind = Kind::kNone;
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;  // lo < x instead of lo <= x
  bool hi_open = false;
  std::vector<std::string> choices;

  static Rule None() { return {}; }
  static Rule Positive() { return Range(0, kInf, true, false); }
  static Rule NonNegative() { return Range(0, kInf); }
  static Rule AtLeast(double lo) { return Range(lo, kInf); }
  static Rule Greater(double lo) { return Range(lo, kInf, true, false); }
  static Rule UnitInterval() { return Range(0, 1); }
  static Rule Range(double lo, double hi, bool lo_open = false, bool hi_open = false) {
    Rule r;
    r.kind = Kind::kRange;
    r.lo = lo;
    r.hi = hi;
    r.lo_open = lo_open;
    r.hi_open = hi_open;
    return r;
  }
  static Rule OneOf(std::vector<std::string> choices) {
    Rule r;
    r.kind = Kind::kOneOf;
    r.choices = std::move(choices);
    return r;
  }
  static Rule NonEmpty() {
    Rule r;
    r.kind = Kind::kNonEmpty;
    return r;
  }

  bool Accepts(double x) const;
  bool Accepts(const std::string& s) const;
  // "sigma_m > 0", "0 <= confidence <= 1", "method in {a, b}".
  std::string Describe(const std::string& field) const;

  static constexpr double kInf = std::numeric_limits<double>::infinity();
};

// How an option is described to users (list, help, docs).
struct FieldInfo {
  std::string name;
  std::string type;  // "double", "int", "bool", "string", "uint64", "list of double", ...
  std::string default_value;
  std::string unit;  // "" when dimensionless
  std::string doc;
  std::string rule;  // "" when unconstrained
};

// Formats a double with the shortest text that parses back to the same value.
std::string FormatDouble(double x);

// Scalar parsers shared by the field list and other readers; each throws
// hb::Error naming `where`, `key`, the value and the expected type.
double ParseDouble(const ConfigNode& node, const std::string& key);
int64_t ParseInt(const ConfigNode& node, const std::string& key);
uint64_t ParseUint64(const ConfigNode& node, const std::string& key);
bool ParseBool(const ConfigNode& node, const std::string& key);
std::string ParseString(const ConfigNode& node, const std::string& key);

// Error for an unknown key, with a "did you mean" and the known keys.
[[noreturn]] void ThrowUnknownKey(const std::string& where, const std::string& context,
                                  const std::string& key,
                                  std::vector<std::string> known);

template <typename T>
class OptionFields {
 public:
  using Member = std::variant<double T::*, int T::*, bool T::*, std::string T::*,
                              uint64_t T::*, std::vector<double> T::*,
                              std::vector<int> T::*, std::vector<std::string> T::*>;

  explicit OptionFields(std::string struct_name) : struct_name_(std::move(struct_name)) {}

  template <typename M>
  OptionFields& Add(std::string name, M T::*member, std::string unit, std::string doc,
                    Rule rule = Rule::None()) {
    fields_.push_back({std::move(name), Member(member), std::move(unit), std::move(doc),
                       std::move(rule)});
    return *this;
  }

  const std::string& struct_name() const { return struct_name_; }

  std::vector<std::string> Names() const {
    std::vector<std::string> names;
    for (const Field& f : fields_) names.push_back(f.name);
    return names;
  }

  // Sets fields from a map node. Keys in `ignored` (e.g. "name", "plugin") are
  // skipped; any other key must be a field.
  void Apply(const ConfigNode& node, T* options,
             const std::set<std::string>& ignored = {}) const {
    if (node.IsNull()) return;
    if (!node.IsMap())
      HB_THROW(node.Where(), ": options of ", struct_name_, " must be a map, got ",
               ConfigNode::KindName(node.kind()));
    for (const ConfigNode::Entry& e : node.entries()) {
      if (ignored.count(e.key)) continue;
      const Field* f = FindField(e.key);
      if (!f) {
        std::vector<std::string> known = Names();
        known.insert(known.end(), ignored.begin(), ignored.end());
        ThrowUnknownKey(e.key_mark.ToString(), struct_name_, e.key, known);
      }
      std::visit([&](auto member) { SetValue(e.value, e.key, &(options->*member)); },
                 f->member);
    }
  }

  // The effective options as a map node, in field order.
  ConfigNode Dump(const T& options) const {
    ConfigNode out = ConfigNode::Map();
    for (const Field& f : fields_)
      std::visit([&](auto member) { out.Set(f.name, ToNode(options.*member)); }, f.member);
    return out;
  }

  // Checks every rule (and that no double is NaN). Throws
  // "Struct::field = value. Violated constraint: rule".
  void Check(const T& options) const {
    for (const Field& f : fields_)
      std::visit([&](auto member) { CheckValue(f, options.*member); }, f.member);
  }

  std::vector<FieldInfo> Describe(const T& defaults = T()) const {
    std::vector<FieldInfo> out;
    for (const Field& f : fields_) {
      FieldInfo info;
      info.name = f.name;
      info.unit = f.unit;
      info.doc = f.doc;
      info.rule = f.rule.kind == Rule::Kind::kNone ? "" : f.rule.Describe(f.name);
      std::visit(
          [&](auto member) {
            info.type = TypeName(defaults.*member);
            info.default_value = Text(defaults.*member);
          },
          f.member);
      out.push_back(std::move(info));
    }
    return out;
  }

 private:
  struct Field {
    std::string name;
    Member member;
    std::string unit;
    std::string doc;
    Rule rule;
  };

  const Field* FindField(const std::string& name) const {
    for (const Field& f : fields_)
      if (f.name == name) return &f;
    return nullptr;
  }

  static void SetValue(const ConfigNode& n, const std::string& key, double* v) {
    *v = ParseDouble(n, key);
  }
  static void SetValue(const ConfigNode& n, const std::string& key, int* v) {
    const int64_t x = ParseInt(n, key);
    if (x < std::numeric_limits<int>::min() || x > std::numeric_limits<int>::max())
      HB_THROW(n.Where(), ": key '", key, "': value ", x, " does not fit an int");
    *v = static_cast<int>(x);
  }
  static void SetValue(const ConfigNode& n, const std::string& key, uint64_t* v) {
    *v = ParseUint64(n, key);
  }
  static void SetValue(const ConfigNode& n, const std::string& key, bool* v) {
    *v = ParseBool(n, key);
  }
  static void SetValue(const ConfigNode& n, const std::string& key, std::string* v) {
    *v = ParseString(n, key);
  }
  template <typename E>
  static void SetValue(const ConfigNode& n, const std::string& key, std::vector<E>* v) {
    std::vector<E> out;
    if (n.IsScalar()) {
      // A single value where a list is expected is a one-element list.
      E e{};
      SetValue(n, key, &e);
      out.push_back(e);
    } else if (n.IsSequence()) {
      for (const ConfigNode& item : n.items()) {
        E e{};
        SetValue(item, key, &e);
        out.push_back(e);
      }
    } else {
      HB_THROW(n.Where(), ": key '", key, "': expected a list, got ",
               ConfigNode::KindName(n.kind()));
    }
    *v = std::move(out);
  }

  static std::string Text(double x) { return FormatDouble(x); }
  static std::string Text(int x) { return std::to_string(x); }
  static std::string Text(uint64_t x) { return std::to_string(x); }
  static std::string Text(bool x) { return x ? "true" : "false"; }
  static std::string Text(const std::string& x) { return x; }
  template <typename E>
  static std::string Text(const std::vector<E>& v) {
    std::string s = "[";
    for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + Text(v[i]);
    return s + "]";
  }

  static const char* TypeName(double) { return "double"; }
  static const char* TypeName(int) { return "int"; }
  static const char* TypeName(uint64_t) { return "uint64"; }
  static const char* TypeName(bool) { return "bool"; }
  static const char* TypeName(const std::string&) { return "string"; }
  static const char* TypeName(const std::vector<double>&) { return "list of double"; }
  static const char* TypeName(const std::vector<int>&) { return "list of int"; }
  static const char* TypeName(const std::vector<std::string>&) { return "list of string"; }

  template <typename V>
  static ConfigNode ToNode(const V& v) {
    return ConfigNode::Scalar(Text(v));
  }
  template <typename E>
  static ConfigNode ToNode(const std::vector<E>& v) {
    ConfigNode seq = ConfigNode::Sequence();
    for (const E& e : v) seq.Append(ConfigNode::Scalar(Text(e)));
    return seq;
  }

  [[noreturn]] void Violated(const Field& f, const std::string& value) const {
    HB_THROW(struct_name_, "::", f.name, " = ", value,
             ". Violated constraint: ", f.rule.Describe(f.name));
  }
  void CheckValue(const Field& f, double x) const {
    if (std::isnan(x)) HB_THROW(struct_name_, "::", f.name, " = nan. Violated constraint: ",
                                f.name, " must be a number");
    if (!f.rule.Accepts(x)) Violated(f, FormatDouble(x));
  }
  void CheckValue(const Field& f, int x) const {
    if (!f.rule.Accepts(static_cast<double>(x))) Violated(f, std::to_string(x));
  }
  void CheckValue(const Field& f, uint64_t x) const {
    if (!f.rule.Accepts(static_cast<double>(x))) Violated(f, std::to_string(x));
  }
  void CheckValue(const Field&, bool) const {}
  void CheckValue(const Field& f, const std::string& s) const {
    if (!f.rule.Accepts(s)) Violated(f, "'" + s + "'");
  }
  template <typename E>
  void CheckValue(const Field& f, const std::vector<E>& v) const {
    if (f.rule.kind == Rule::Kind::kNonEmpty) {
      if (v.empty()) Violated(f, "[]");
      return;
    }
    for (const E& e : v) CheckValue(f, e);
  }

  std::string struct_name_;
  std::vector<Field> fields_;
};

}  // namespace hb
