// libFuzzer target: MMPose JSON (one file of frames per camera) through the `precomputed` detector.
#include "tests/fuzz/precomputed_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return hb::fuzz::DetectFuzzedFiles(data, size, "mmpose_json", "mmpose/{camera}.json",
                                     "mmpose/{camera}.json");
}
