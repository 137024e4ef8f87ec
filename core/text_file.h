#pragma once

// Whole text files: read one, write one atomically (used by the rig readers
// and writers, the run directory's records and the detector-statistics
// outputs).

#include <string>

namespace hb {

// The largest text file ReadTextFile reads (config, rig and marker files are
// kilobytes; 256 MiB leaves room for long detection tables).
inline constexpr unsigned long long kMaxTextFileBytes = 256ull << 20;

// The whole file as bytes; throws hb::Error "PATH: no such file" / "PATH:
// cannot read it" / "PATH: is a directory, expected a file" / "PATH: is not a
// regular file ..." (devices and pipes, which could be read forever) / a
// file over kMaxTextFileBytes.
std::string ReadTextFile(const std::string& path);

// Writes `text` to `path` through a temporary file in the same directory and
// a rename, so that a reader never sees a half-written file. Throws hb::Error
// naming the path when it cannot.
void WriteTextFileAtomically(const std::string& path, const std::string& text);

}  // namespace hb
