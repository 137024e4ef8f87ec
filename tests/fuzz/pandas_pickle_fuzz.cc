// libFuzzer target: the protocol-0 pickle parser that reads the column names of DeepLabCut's HDF5 files.
#include <string>

#include "core/error.h"
#include "detectors/tool_formats.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  return hb::fuzz::ExpectOnlyHbErrors([&] { hb::ParseProtocol0StringTuples(text, "fuzz"); });
}
