#pragma once

// A content hash of the files a detector reads (Detector::ResourcePaths:
// model weights, detection files): part of a task's detections key, so that
// editing such a file reruns the detection and nothing else does
// (docs/running.md "Resuming").

#include <string>
#include <vector>

namespace hb {

// FNV-1a 64 (core/trial_hash.h StableHasher) over "handbench resources v1"
// and the number of paths, then per path in the given order (the path itself
// is not hashed: the same files reached from another working directory hash
// the same; the options that name them are in the task's config anyway):
// - a regular file: the tag "file", its size and its bytes;
// - a directory: the tag "dir", then for each regular file directly in it
//   (not recursively), in byte order of the names: its name, size and bytes;
// - anything else (missing, unreadable): the tag "missing".
// Modification times are not hashed: rewriting a file with the same bytes
// keeps the hash. 16 lowercase hex digits. Throws hb::Error naming a file
// that exists but cannot be read.
std::string ResourceHashHex(const std::vector<std::string>& paths);

}  // namespace hb
