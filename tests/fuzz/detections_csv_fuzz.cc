// libFuzzer target: a detections CSV (frame,camera,keypoint,u,v,confidence) through `precomputed`.
#include "tests/fuzz/precomputed_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return hb::fuzz::DetectFuzzedFiles(data, size, "csv", "detections.csv", "detections.csv");
}
