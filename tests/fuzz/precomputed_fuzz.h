#pragma once

// The `precomputed` detector on fuzzed files: every camera of the committed
// fixture rig (tests/data/recordings/trial1) reads the same fuzzed bytes in the
// given format, as a user's detection files would be laid out.

#include <string>

#include "core/error.h"
#include "core/keypoint_set.h"
#include "core/rig_io.h"
#include "detectors/precomputed.h"
#include "tests/fuzz/fuzz_input.h"

namespace hb::fuzz {

// `option_path` is the detector's `path` option; `file` the path of the file
// each camera reads under the trial folder; in both `{camera}` stands for the
// camera's name.
inline int DetectFuzzedFiles(const uint8_t* data, size_t size, const std::string& format,
                             const std::string& option_path, const std::string& file) {
  static const Rig rig = ReadRig(std::string(HB_SOURCE_DIR) +
                                 "/tests/data/recordings/trial1/calibration.toml");
  static const KeypointSet keypoints = KeypointSet::FromNames(
      "fixture5", {"head", "neck", "lwrist", "rwrist", "hip"},
      {{"head", "neck"}, {"neck", "lwrist"}, {"neck", "rwrist"}, {"neck", "hip"}});
  for (size_t c = 0; c < rig.size(); ++c) {
    const Camera& camera = rig[c];
    std::string name = file;
    for (size_t at; (at = name.find("{camera}")) != std::string::npos;)
      name.replace(at, 8, camera.name());
    WriteInput(data, size, "trial/" + name);
  }
  PrecomputedOptions o;
  o.format = format;
  o.path = option_path;
  o.file_keypoints = {"neck", "head", "rwrist", "lwrist", "hip", "nose"};
  DetectorInput in;
  in.rig = &rig;
  in.keypoints = &keypoints;
  in.source_path = WorkDir() + "/trial";
  in.fps_hz = 30;
  return ExpectOnlyHbErrors([&] { PrecomputedDetector(o).Detect(in); });
}

}  // namespace hb::fuzz
