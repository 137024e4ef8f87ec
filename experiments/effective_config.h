#pragma once

// The effective experiment: the whole experiment file with every default
// filled in, as the runner sees it. Recorded next to the file as written in
// the merged results' /meta (attribute `effective_config`,
// docs/hdf5_schema.md), so a reader sees every option's value without
// knowing this version's defaults.

#include <string>

#include "experiments/experiment.h"

namespace hb {

// YAML text of `spec` with defaults filled in: name, seed, data (the keys of
// its source only, as in each task's effective config), model, marker_map,
// detectors and methods (name, plugin, then every option of the plugin),
// metrics, compare, and the sweep as written (absent without one). It parses
// back (ParseExperiment, with the same file name for relative paths) to an
// experiment that expands to the same tasks.
std::string EffectiveExperimentYaml(const ExperimentSpec& spec);

}  // namespace hb
