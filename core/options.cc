#include "core/options.h"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <limits>
#include <optional>

#include "core/input_limits.h"

namespace hb {

bool Rule::Accepts(double x) const {
  switch (kind) {
    case Kind::kNone: return true;
    case Kind::kRange:
      if (std::isnan(x)) return false;
      if (lo_open ? !(x > lo) : !(x >= lo)) return false;
      if (hi_open ? !(x < hi) : !(x <= hi)) return false;
      return true;
    case Kind::kOneOf: return true;
    case Kind::kNonEmpty: return true;
  }
  return true;
}

bool Rule::Accepts(const std::string& s) const {
  switch (kind) {
    case Kind::kOneOf: return std::find(choices.begin(), choices.end(), s) != choices.end();
    case Kind::kNonEmpty: return !s.empty();
    default: return true;
  }
}

std::string Rule::Describe(const std::string& field) const {
  switch (kind) {
    case Kind::kNone: return "";
    case Kind::kRange: {
      const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
      if (has_lo && has_hi)
        return StrCat(FormatDouble(lo), lo_open ? " < " : " <= ", field,
                      hi_open ? " < " : " <= ", FormatDouble(hi));
      if (has_lo) return StrCat(field, lo_open ? " > " : " >= ", FormatDouble(lo));
      if (has_hi) return StrCat(field, hi_open ? " < " : " <= ", FormatDouble(hi));
      return "";
    }
    case Kind::kOneOf: return StrCat(field, " in {", Join(choices, ", "), "}");
    case Kind::kNonEmpty: return StrCat(field, " is not empty");
  }
  return "";
}

std::string FormatDouble(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof(buf), x);
  HB_CHECK(ec == std::errc());
  return std::string(buf, end);
}

namespace {

const std::string& ScalarOrThrow(const ConfigNode& node, const std::string& key,
                                 const char* expected) {
  if (!node.IsScalar())
    HB_THROW(node.Where(), ": key '", key, "': expected ", expected, ", got ",
             ConfigNode::KindName(node.kind()));
  return node.scalar();
}

}  // namespace

double ParseDouble(const ConfigNode& node, const std::string& key) {
  const std::string& s = ScalarOrThrow(node, key, "a number (double)");
  std::string t = s;
  // YAML 1.2 spellings of the special values.
  if (t == ".nan" || t == ".NaN" || t == ".NAN" || t == "nan" || t == "NaN")
    HB_THROW(node.Where(), ": key '", key, "': value '", s, "' is not allowed (NaN)");
  // Decimal only: strtod would also read hexadecimal ("0x10" = 16) and
  // "inf"/"infinity".
  const bool decimal = t.find_first_not_of("0123456789+-.eE") == std::string::npos;
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(t.c_str(), &end);
  if (t.empty() || !decimal || end != t.c_str() + t.size() || errno == ERANGE)
    HB_THROW(node.Where(), ": key '", key, "': value '", s,
             "' is not a number (expected double)");
  if (!std::isfinite(x))
    HB_THROW(node.Where(), ": key '", key, "': value '", s, "' is not finite");
  return x;
}

int64_t ParseInt(const ConfigNode& node, const std::string& key) {
  const std::string& s = ScalarOrThrow(node, key, "an integer (int)");
  const std::optional<int64_t> x = ParseInteger(s, std::numeric_limits<int64_t>::min(),
                                                std::numeric_limits<int64_t>::max());
  if (!x)
    HB_THROW(node.Where(), ": key '", key, "': value '", s,
             "' is not an integer (expected int)");
  return *x;
}

uint64_t ParseUint64(const ConfigNode& node, const std::string& key) {
  const std::string& s = ScalarOrThrow(node, key, "a non-negative integer (uint64)");
  char* end = nullptr;
  errno = 0;
  if (s.empty() || s[0] == '-')
    HB_THROW(node.Where(), ": key '", key, "': value '", s,
             "' is not a non-negative integer (expected uint64)");
  const unsigned long long x = std::strtoull(s.c_str(), &end, 10);
  if (end != s.c_str() + s.size() || errno == ERANGE)
    HB_THROW(node.Where(), ": key '", key, "': value '", s,
             "' is not a non-negative integer (expected uint64)");
  return x;
}

bool ParseBool(const ConfigNode& node, const std::string& key) {
  const std::string& s = ScalarOrThrow(node, key, "a boolean (true/false)");
  if (s == "true" || s == "True" || s == "TRUE" || s == "yes" || s == "on") return true;
  if (s == "false" || s == "False" || s == "FALSE" || s == "no" || s == "off") return false;
  HB_THROW(node.Where(), ": key '", key, "': value '", s,
           "' is not a boolean (expected true or false)");
}

std::string ParseString(const ConfigNode& node, const std::string& key) {
  return ScalarOrThrow(node, key, "a string");
}

void ThrowUnknownKey(const std::string& where, const std::string& context,
                     const std::string& key, std::vector<std::string> known) {
  std::sort(known.begin(), known.end());
  std::string msg = StrCat(where, ": unknown key '", key, "' in ", context, ".");
  const std::string guess = ClosestMatch(key, known);
  if (!guess.empty()) msg += StrCat(" Did you mean '", guess, "'?");
  msg += StrCat(" Known keys: ", Join(known, ", "));
  throw Error(msg);
}

}  // namespace hb
