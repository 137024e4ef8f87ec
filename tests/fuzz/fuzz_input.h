#pragma once

// What every libFuzzer target in tests/fuzz shares (docs/reliability.md
// "Fuzzing"): the input bytes as a file (the readers take paths, as a user's
// files are), and the rule that a reader may only answer bad input with
// hb::Error. Any other exception escaping a reader is a finding: it is
// printed and the process aborts, which libFuzzer records as a crash with the
// input that caused it.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace hb::fuzz {

// A folder private to this process (under $TMPDIR, else /tmp), made once.
const std::string& WorkDir();

// Writes the bytes to WorkDir()/relative_path (folders made as needed) and
// returns the full path.
std::string WriteInput(const uint8_t* data, size_t size, const std::string& relative_path);

// Runs `read`; returns 0 when it returns or throws hb::Error, aborts with the
// exception's message for anything else.
int ExpectOnlyHbErrors(const std::function<void()>& read);

}  // namespace hb::fuzz
