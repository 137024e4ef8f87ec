// libFuzzer target: a DeepLabCut CSV (header rows scorer, [individuals,] bodyparts, coords) per camera through `precomputed`.
#include "tests/fuzz/precomputed_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return hb::fuzz::DetectFuzzedFiles(data, size, "dlc_csv", "{camera}.csv", "{camera}.csv");
}
