#pragma once

// The committed recordings fixture (tests/data/recordings, written by its
// make_fixture.py) as the detector tests use it: its trial directory, its
// five-keypoint set and its rig of three pinhole cameras.

#include <string>

#include "core/camera.h"
#include "core/keypoint_set.h"
#include "core/rig_io.h"
#include "tests/testing.h"

namespace hb::testing {

inline std::string FixtureDir() { return SourcePath("tests/data/recordings/trial1"); }

inline const KeypointSet& Fixture5() {
  static const KeypointSet set = KeypointSet::FromNames(
      "fixture5", {"head", "neck", "lwrist", "rwrist", "hip"},
      {{"head", "neck"}, {"neck", "lwrist"}, {"neck", "rwrist"}, {"neck", "hip"}});
  return set;
}

inline const Rig& FixtureRig() {
  static const Rig rig = ReadRig(FixtureDir() + "/calibration.toml");
  return rig;
}

}  // namespace hb::testing
