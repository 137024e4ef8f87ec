#pragma once

// `handbench detect CONFIG -o DETECTIONS.h5` (docs/running.md "Detections
// once, methods many times"): runs every configured detector once on every
// trial of an experiment and stores the detections in a detections file
// (detectors/detections_h5.h; docs/hdf5_schema.md "Detections files"), which
// the `precomputed` detector reads back (format: handbench_h5), bit-identical.

#include <ostream>
#include <string>

namespace hb {

// Writes the file atomically (a temporary name, then a rename). Returns the
// number of (trial, detector) entries written. Throws hb::Error naming the
// detector and trial when one fails (no file is left behind).
int DetectCommand(const std::string& config, const std::string& out_path, std::ostream& log);

}  // namespace hb
