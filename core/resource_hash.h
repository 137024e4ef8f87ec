#pragma once

// A content hash of the files a detector reads (Detector::ResourcePaths:
// model weights, detection files): part of a task's detections key, so that
// editing such a file reruns the detection and nothing else does
// (docs/detectors.md "The files a detector reads are part of its detections'
// key").

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace hb {

// Per-path content hashes already computed (a model file named by every
// trial's tasks is read once per expansion, not once per trial). Not
// thread-safe; the contents are assumed not to change while it lives.
using ResourceHashCache = std::map<std::string, uint64_t>;

// FNV-1a 64 (core/trial_hash.h StableHasher) over "handbench resources v1"
// and the number of paths, then per path in the given order its content
// hash: FNV-1a 64 over
// - a regular file: the tag "file", its size and its bytes;
// - a directory: the tag "dir", then for each regular file directly in it
//   (not recursively), in byte order of the names: its name, size and bytes;
// - anything else (missing, unreadable): the tag "missing".
// The path itself is not hashed (the same files reached from another working
// directory hash the same; the options that name them are in the task's
// config anyway), nor are modification times: rewriting a file with the same
// bytes keeps the hash. 16 lowercase hex digits. Throws hb::Error naming a
// file that exists but cannot be read.
std::string ResourceHashHex(const std::vector<std::string>& paths,
                            ResourceHashCache* cache = nullptr);

}  // namespace hb
