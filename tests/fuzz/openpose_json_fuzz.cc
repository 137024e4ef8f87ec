// libFuzzer target: OpenPose per-frame JSON files through the `precomputed` detector.
#include "tests/fuzz/precomputed_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return hb::fuzz::DetectFuzzedFiles(data, size, "openpose_json", "pose/{camera}_json",
                                     "pose/{camera}_json/{camera}.0000.json");
}
