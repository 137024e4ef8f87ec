#pragma once

// A content hash of a trial's data as the runner loaded it: what lets two
// results files (two runs, e.g. a new detector's and a published baseline's)
// prove that a trial id names the same data in both, whatever the
// experiments were called (docs/hdf5_schema.md "Trial data hash").
//
// FNV-1a 64 (as the task ids, core/random.h HashName) over a fixed byte
// encoding that does not depend on the machine's endianness, the thread
// count or the order in which tasks ran: integers as 8 little-endian bytes,
// doubles as their IEEE-754 binary64 bit pattern in little-endian order
// (full precision; -0 is written as +0 and every NaN as the one quiet NaN
// 0x7ff8000000000000, so only values count), strings and arrays as their
// length (8 bytes) followed by their elements.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/data.h"

namespace hb {

// Incremental FNV-1a 64 over the encoding above.
class StableHasher {
 public:
  void AddU64(uint64_t value);
  void AddI64(int64_t value) { AddU64(static_cast<uint64_t>(value)); }
  void AddDouble(double value);
  void AddString(std::string_view text);
  void AddDoubles(const std::vector<double>& values);
  void AddStrings(const std::vector<std::string>& texts);
  void AddBytes(const std::vector<uint8_t>& bytes);
  // The bytes themselves, without a length (a file's contents after its size).
  void AddRaw(const char* data, size_t size);
  uint64_t value() const { return hash_; }

 private:
  void AddByte(uint8_t byte);
  uint64_t hash_ = 0xcbf29ce484222325ull;  // FNV-1a offset basis
};

// The trial data hash, in this order (each part as encoded above):
//   1. the text "handbench trial data v1" (the encoding's version);
//   2. fps_hz: the frame rate the runner gives the detectors, from which the
//      frames' timestamps are t / fps_hz;
//   3. the rig: number of cameras, then per camera in rig order its name,
//      width, height (px), mrcal lens model name, intrinsics, and
//      cam_from_world as the rotation vector (rad) and translation (m);
//   4. the keypoint set's names in order;
//   5. the frame count (the ground truth's frames; 0 without ground truth);
//   6. ground truth present (1) or not (0); when present: the number of
//      points J, keypoints_in_world
//      [T][J][3] (m), joint_names, joint_angles [T][Q], scale_group_names,
//      scales, marker_offsets_m [J][3] and the occlusion flags [T][C][J].
// Not hashed: the trial id, subject and task (trials are paired by id; the
// hash says whether the data under that id is the same), detections (they
// are the detectors' output, or for recordings the `precomputed` detector's
// input files), video paths (absolute, machine-dependent) and the ground
// truth's joint kinds (a property of the model, absent in older files).
uint64_t TrialDataHash(const Trial& trial, double fps_hz);
// The same as 16 lowercase hex digits (the form stored in results files).
std::string TrialDataHashHex(const Trial& trial, double fps_hz);

}  // namespace hb
