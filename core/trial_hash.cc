#include "core/trial_hash.h"

#include <cmath>
#include <cstdio>
#include <cstring>

namespace hb {

void StableHasher::AddByte(uint8_t byte) {
  hash_ ^= byte;
  hash_ *= 0x100000001b3ull;  // FNV prime
}

void StableHasher::AddRaw(const char* data, size_t size) {
  for (size_t i = 0; i < size; ++i) AddByte(static_cast<uint8_t>(data[i]));
}

void StableHasher::AddU64(uint64_t value) {
  // Least significant byte first, whatever the machine's byte order.
  for (int i = 0; i < 8; ++i) AddByte(static_cast<uint8_t>(value >> (8 * i)));
}

void StableHasher::AddDouble(double value) {
  uint64_t bits = 0;
  if (std::isnan(value)) {
    bits = 0x7ff8000000000000ull;
  } else {
    if (value == 0) value = 0;  // -0 -> +0
    static_assert(sizeof(double) == sizeof(uint64_t), "binary64 doubles");
    std::memcpy(&bits, &value, sizeof(bits));
  }
  AddU64(bits);
}

void StableHasher::AddString(std::string_view text) {
  AddU64(text.size());
  for (const char c : text) AddByte(static_cast<uint8_t>(c));
}

void StableHasher::AddDoubles(const std::vector<double>& values) {
  AddU64(values.size());
  for (const double v : values) AddDouble(v);
}

void StableHasher::AddStrings(const std::vector<std::string>& texts) {
  AddU64(texts.size());
  for (const std::string& t : texts) AddString(t);
}

void StableHasher::AddBytes(const std::vector<uint8_t>& bytes) {
  AddU64(bytes.size());
  for (const uint8_t b : bytes) AddByte(b);
}

uint64_t TrialDataHash(const Trial& trial, double fps_hz) {
  StableHasher h;
  h.AddString("handbench trial data v1");
  h.AddDouble(fps_hz);
  h.AddU64(trial.rig.size());
  for (const Camera& cam : trial.rig.cameras()) {
    h.AddString(cam.name());
    h.AddI64(cam.width());
    h.AddI64(cam.height());
    h.AddString(cam.lens().Name());
    h.AddDoubles(cam.intrinsics());
    for (int i = 0; i < 3; ++i) h.AddDouble(cam.cam_from_world().r()[i]);
    for (int i = 0; i < 3; ++i) h.AddDouble(cam.cam_from_world().t()[i]);
  }
  h.AddStrings(trial.keypoints.names());
  const GroundTruth* gt = trial.ground_truth ? &*trial.ground_truth : nullptr;
  h.AddI64(gt != nullptr ? gt->keypoints_in_world.num_frames() : 0);
  h.AddU64(gt != nullptr ? 1 : 0);
  if (gt != nullptr) {
    h.AddI64(gt->keypoints_in_world.num_points());
    h.AddDoubles(gt->keypoints_in_world.data());
    h.AddStrings(gt->joint_names);
    h.AddDoubles(gt->joint_angles);
    h.AddStrings(gt->scale_group_names);
    h.AddDoubles(gt->scales);
    h.AddDoubles(gt->marker_offsets_m);
    h.AddBytes(gt->occluded);
  }
  return h.value();
}

std::string TrialDataHashHex(const Trial& trial, double fps_hz) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx",
                static_cast<unsigned long long>(TrialDataHash(trial, fps_hz)));
  return buf;
}

}  // namespace hb
