// libFuzzer target: a model's marker map YAML (keypoint -> MJCF site, scale groups).
#include "core/marker_map.h"
#include "experiments/yaml_config.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = hb::fuzz::WriteInput(data, size, "model.map.yaml");
  return hb::fuzz::ExpectOnlyHbErrors([&] { hb::MarkerMap::FromConfig(hb::LoadYamlFile(path)); });
}
