#pragma once

// Helpers shared by the tests.

#include <string>

#include "core/error.h"

namespace hb::testing {

// A fresh, empty directory for one test, under the build tree; removed when
// the object goes out of scope unless HB_KEEP_TEST_DIRS is set.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// Path of a file in the source tree: SourcePath("models/arm_hand_right.xml").
std::string SourcePath(const std::string& relative);
// The built handbench program (the build tree's top-level handbench).
std::string HandbenchExe();
// ../shared/data (next to the checkout); empty when absent, so tests can skip.
std::string SharedDataDir();
// Writes text to a file (throws on failure).
void WriteFile(const std::string& path, const std::string& text);
std::string ReadFile(const std::string& path);
// Runs a shell command; returns its exit status and captures stdout+stderr.
int RunCommand(const std::string& command, std::string* output);

// The message of the hb::Error that f() throws; "" when it throws none (so
// that a HasSubstr expectation on the message fails).
template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace hb::testing
