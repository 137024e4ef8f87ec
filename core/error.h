#pragma once

// Error handling (docs/style.md "Errors"):
// - a broken internal invariant is a programming error: HB_CHECK aborts with
//   the condition, file and line;
// - bad input, configuration or I/O throws hb::Error whose message names the
//   file, line, field and value and says what is allowed;
// - an expected numerical outcome is a status value, not an exception.

#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace hb {

// Exception for bad input, configuration or I/O. The message is complete and
// meant for the user: "rig.toml: [cam_2].matrix: expected 3x3 numbers, got 8".
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Builds a message from streamable parts: HB_THROW("file ", path, ": bad").
template <typename... Args>
std::string StrCat(const Args&... args) {
  std::ostringstream os;
  os.precision(17);
  (os << ... << args);
  return os.str();
}

[[noreturn]] void CheckFailed(const char* condition, const char* file, int line,
                              const std::string& message);

// Joins items with a separator: Join({"a","b"}, ", ") == "a, b".
std::string Join(const std::vector<std::string>& items, std::string_view sep);

// Levenshtein edit distance, for "did you mean" suggestions.
int EditDistance(std::string_view a, std::string_view b);

// The candidate closest to `name` if it is a plausible misspelling (edit
// distance at most max(1, |name|/3)); empty otherwise.
std::string ClosestMatch(std::string_view name,
                         const std::vector<std::string>& candidates);

// "Unknown method 'two_stag'. Did you mean 'two_stage'? Known: a, b, c".
std::string UnknownNameMessage(std::string_view what, std::string_view name,
                               std::vector<std::string> known);

}  // namespace hb

#define HB_THROW(...) throw ::hb::Error(::hb::StrCat(__VA_ARGS__))

#define HB_CHECK(cond, ...)                                              \
  do {                                                                   \
    if (!(cond))                                                         \
      ::hb::CheckFailed(#cond, __FILE__, __LINE__, ::hb::StrCat("" __VA_ARGS__)); \
  } while (0)
