#pragma once

// Bounds on what an input file may ask for and the checked number readers
// every reader uses (docs/reliability.md "Malformed inputs"): integers are
// read with a range check (no wrap, no narrowing), sizes are bounded before
// anything is allocated, and a YAML file cannot expand its aliases without
// limit.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace hb {

// Width or height of an image, pixels (every rig format).
inline constexpr int64_t kMaxImageSidePx = 1000000;
// A frame id or frame index in a detection file (OpenPose/MMPose/CSV).
inline constexpr int64_t kMaxFrameId = 100000000;
// Nodes one YAML file may expand to, aliases counted each time they are used
// (a "billion laughs" file is refused before it exhausts memory).
inline constexpr int64_t kMaxConfigNodes = 1000000;
// Numbers in one array of a rig file (a camera needs a few dozen).
inline constexpr int64_t kMaxRigArrayNumbers = 10000;

// `text` as a decimal integer in [lo, hi]: optional sign and digits only, no
// spaces, no wrap-around; nullopt otherwise.
std::optional<int64_t> ParseInteger(std::string_view text, int64_t lo, int64_t hi);

// As ParseInteger; throws hb::Error "WHERE = 'TEXT': expected an integer in
// [LO, HI]" (what = e.g. "a frame id") otherwise.
int64_t ParseIntegerOrThrow(std::string_view text, int64_t lo, int64_t hi,
                            const std::string& where, const std::string& what = "an integer");

// A number read as a double that must be a whole number in [lo, hi] (JSON,
// mrcal and TOML lists); throws hb::Error "WHERE = VALUE: expected WHAT, a
// whole number in [LO, HI]" otherwise.
int64_t WholeNumberOrThrow(double value, int64_t lo, int64_t hi, const std::string& where,
                           const std::string& what = "an integer");

// Counts the nodes a YAML reader builds (aliases expanded) and throws
// hb::Error naming `source` when there are more than kMaxConfigNodes.
class NodeBudget {
 public:
  explicit NodeBudget(std::string source, int64_t max_nodes = kMaxConfigNodes)
      : source_(std::move(source)), left_(max_nodes), max_(max_nodes) {}
  void Take();

 private:
  std::string source_;
  int64_t left_;
  int64_t max_;
};

// Runs read() and turns any exception but hb::Error into one that names
// `input` ("PATH: internal error while reading it: ..."; "PATH: out of memory
// while reading it"), so that no reader lets an anonymous std::exception out.
template <typename F>
auto ReadingInput(const std::string& input, F read) -> decltype(read());

[[noreturn]] void RethrowNamingInput(const std::string& input);

template <typename F>
auto ReadingInput(const std::string& input, F read) -> decltype(read()) {
  try {
    return read();
  } catch (...) {
    RethrowNamingInput(input);
  }
}

}  // namespace hb
