// libFuzzer target: a keypoint-set YAML file (names, skeleton edges, groups).
#include "core/keypoint_set.h"
#include "experiments/yaml_config.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = hb::fuzz::WriteInput(data, size, "keypoints.yaml");
  return hb::fuzz::ExpectOnlyHbErrors(
      [&] { hb::KeypointSet::FromConfig(hb::LoadYamlFile(path)); });
}
