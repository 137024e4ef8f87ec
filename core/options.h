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
  explicit OptionFields(std::string struct_name) : struct_name_(std::move(struct_name)) {}

  // One field: `name` in YAML, `member` in T. Types: double, int, bool,
  // std::string, uint64_t and vectors of double, int and std::string.
  template <typename M>
  OptionFields& Add(std::string name, M T::*member, std::string unit, std::string doc,
                    Rule rule = Rule::None()) {
    Field f;
    f.name = std::move(name);
    f.unit = std::move(unit);
    f.doc = std::move(doc);
    f.rule = std::move(rule);
    f.set = [member](const ConfigNode& n, const std::string& key, T* o) {
      SetValue(n, key, &(o->*member));
    };
    f.dump = [member](const T& o) { return ToNode(o.*member); };
    f.check = [member](const T& o, const std::string& struct_name, const std::string& field,
                       const Rule& r) { CheckValue(struct_name, field, r, o.*member); };
    f.type = [member](const T& o) { return std::string(TypeName(o.*member)); };
    f.text = [member](const T& o) { return Text(o.*member); };
    fields_.push_back(std::move(f));
    return *this;
  }

  // Every field of the sub-struct `T::*member` as a field of T, named
  // prefix + its name, documented doc_prefix + its doc, with its unit and
  // rule: options that belong together are declared once, in their own
  // struct, and reached from YAML through the struct that holds them. Check
  // names the field as T's ("EndToEndOptions::mlp_iterations = 0. ...").
  template <typename S>
  OptionFields& AddGroup(const std::string& prefix, S T::*member, const OptionFields<S>& sub,
                         const std::string& doc_prefix = "") {
    for (const typename OptionFields<S>::Field& g : sub.fields_) {
      Field f;
      f.name = prefix + g.name;
      f.unit = g.unit;
      f.doc = doc_prefix + g.doc;
      f.rule = g.rule;
      f.set = [member, set = g.set](const ConfigNode& n, const std::string& key, T* o) {
        set(n, key, &(o->*member));
      };
      f.dump = [member, dump = g.dump](const T& o) { return dump(o.*member); };
      f.check = [member, check = g.check](const T& o, const std::string& struct_name,
                                          const std::string& field, const Rule& r) {
        check(o.*member, struct_name, field, r);
      };
      f.type = [member, type = g.type](const T& o) { return type(o.*member); };
      f.text = [member, text = g.text](const T& o) { return text(o.*member); };
      fields_.push_back(std::move(f));
    }
    return *this;
  }

  // A preset: options that start from values a few keys select (e.g.
  // end_to_end's mlp_preset, synthetic_error's preset and world). Apply
  // sets each key of `keys` the config holds, in this order, calling
  // apply(options) after each (an hb::Error it throws, e.g. for an unknown
  // preset, is reported at that key's file:line); with none of them given,
  // apply(options) runs once on the defaults. Every key of the map is
  // applied after that, so explicit keys win over the preset.
  OptionFields& Preset(std::vector<std::string> keys, std::function<void(T*)> apply) {
    preset_keys_ = std::move(keys);
    preset_ = std::move(apply);
    return *this;
  }

  const std::string& struct_name() const { return struct_name_; }

  std::vector<std::string> Names() const {
    std::vector<std::string> names;
    for (const Field& f : fields_) names.push_back(f.name);
    return names;
  }

  // Sets fields from a map node (the preset first, see Preset). Keys in
  // `ignored` (e.g. "name", "plugin") are skipped; any other key must be a
  // field.
  void Apply(const ConfigNode& node, T* options,
             const std::set<std::string>& ignored = {}) const {
    if (!node.IsNull() && !node.IsMap())
      HB_THROW(node.Where(), ": options of ", struct_name_, " must be a map, got ",
               ConfigNode::KindName(node.kind()));
    if (preset_) {
      bool given = false;
      for (const std::string& key : preset_keys_) {
        const ConfigNode* p = node.IsMap() ? node.Find(key) : nullptr;
        if (!p) continue;
        const Field* f = FindField(key);
        HB_CHECK(f != nullptr, "preset key '", key, "' is not a field of ", struct_name_);
        f->set(*p, key, options);
        try {
          preset_(options);
        } catch (const Error& e) {
          HB_THROW(p->Where(), ": key '", key, "': ", e.what());
        }
        given = true;
      }
      if (!given) preset_(options);
    }
    if (node.IsNull()) return;
    for (const ConfigNode::Entry& e : node.entries()) {
      if (ignored.count(e.key)) continue;
      const Field* f = FindField(e.key);
      if (!f) {
        std::vector<std::string> known = Names();
        known.insert(known.end(), ignored.begin(), ignored.end());
        ThrowUnknownKey(e.key_mark.ToString(), struct_name_, e.key, known);
      }
      f->set(e.value, e.key, options);
    }
  }

  // The effective options as a map node, in field order.
  ConfigNode Dump(const T& options) const {
    ConfigNode out = ConfigNode::Map();
    for (const Field& f : fields_) out.Set(f.name, f.dump(options));
    return out;
  }

  // Checks every rule (and that no double is NaN). Throws
  // "Struct::field = value. Violated constraint: rule".
  void Check(const T& options) const {
    for (const Field& f : fields_) f.check(options, struct_name_, f.name, f.rule);
  }

  std::vector<FieldInfo> Describe(const T& defaults = T()) const {
    std::vector<FieldInfo> out;
    for (const Field& f : fields_) {
      FieldInfo info;
      info.name = f.name;
      info.unit = f.unit;
      info.doc = f.doc;
      info.rule = f.rule.kind == Rule::Kind::kNone ? "" : f.rule.Describe(f.name);
      info.type = f.type(defaults);
      info.default_value = f.text(defaults);
      out.push_back(std::move(info));
    }
    return out;
  }

 private:
  template <typename U>
  friend class OptionFields;

  // A field, type-erased: what Add knows about its member, as functions of
  // the whole options struct (AddGroup composes them with a sub-struct's).
  struct Field {
    std::string name;
    std::string unit;
    std::string doc;
    Rule rule;
    std::function<void(const ConfigNode&, const std::string&, T*)> set;
    std::function<ConfigNode(const T&)> dump;
    std::function<void(const T&, const std::string&, const std::string&, const Rule&)> check;
    std::function<std::string(const T&)> type;
    std::function<std::string(const T&)> text;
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

  [[noreturn]] static void Violated(const std::string& struct_name, const std::string& field,
                                    const Rule& rule, const std::string& value) {
    HB_THROW(struct_name, "::", field, " = ", value, ". Violated constraint: ", rule.Describe(field));
  }
  static void CheckValue(const std::string& s, const std::string& f, const Rule& r, double x) {
    if (std::isnan(x)) HB_THROW(s, "::", f, " = nan. Violated constraint: ", f, " must be a number");
    if (!r.Accepts(x)) Violated(s, f, r, FormatDouble(x));
  }
  static void CheckValue(const std::string& s, const std::string& f, const Rule& r, int x) {
    if (!r.Accepts(static_cast<double>(x))) Violated(s, f, r, std::to_string(x));
  }
  static void CheckValue(const std::string& s, const std::string& f, const Rule& r, uint64_t x) {
    if (!r.Accepts(static_cast<double>(x))) Violated(s, f, r, std::to_string(x));
  }
  static void CheckValue(const std::string&, const std::string&, const Rule&, bool) {}
  static void CheckValue(const std::string& s, const std::string& f, const Rule& r,
                         const std::string& x) {
    if (!r.Accepts(x)) Violated(s, f, r, "'" + x + "'");
  }
  template <typename E>
  static void CheckValue(const std::string& s, const std::string& f, const Rule& r,
                         const std::vector<E>& v) {
    if (r.kind == Rule::Kind::kNonEmpty) {
      if (v.empty()) Violated(s, f, r, "[]");
      return;
    }
    for (const E& e : v) CheckValue(s, f, r, e);
  }

  std::string struct_name_;
  std::vector<Field> fields_;
  std::vector<std::string> preset_keys_;
  std::function<void(T*)> preset_;
};

}  // namespace hb
