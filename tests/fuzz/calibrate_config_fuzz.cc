// libFuzzer target: a `handbench calibrate` configuration YAML.
#include "core/calibration/config.h"
#include "experiments/yaml_config.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = hb::fuzz::WriteInput(data, size, "calibrate.yaml");
  return hb::fuzz::ExpectOnlyHbErrors(
      [&] { hb::ParseCalibrationConfig(hb::LoadYamlFile(path), hb::fuzz::WorkDir()); });
}
