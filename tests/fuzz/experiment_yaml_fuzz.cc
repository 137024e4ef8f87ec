// libFuzzer target: an experiment YAML file, read and checked as `handbench run` does.
#include "experiments/experiment.h"
#include "experiments/builtin_plugins.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const hb::Plugins plugins = hb::MakeBuiltinPlugins();
  const std::string path = hb::fuzz::WriteInput(data, size, "experiment.yaml");
  return hb::fuzz::ExpectOnlyHbErrors([&] { hb::LoadExperiment(path, plugins); });
}
