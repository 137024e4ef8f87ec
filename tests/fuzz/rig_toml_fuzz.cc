// libFuzzer target: the calibration.toml rig reader (Pose2Sim / anipose / handbench).
#include "core/rig_io.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = hb::fuzz::WriteInput(data, size, "rig.toml");
  return hb::fuzz::ExpectOnlyHbErrors([&] { hb::ReadRig(path, hb::RigFormat::kToml); });
}
