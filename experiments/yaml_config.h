#pragma once

// YAML -> ConfigNode. yaml-cpp stays in experiments/ (docs/architecture.md s.1); every
// key and value keeps its file and line so that errors further down can say
// "experiment.yaml:12: unknown key 'sigmaa' ...".

#include <string>

#include "core/config.h"

namespace hb {

// Parses a YAML file. Throws hb::Error with file:line for syntax errors, for a
// missing or unreadable file, and for duplicate keys.
ConfigNode LoadYamlFile(const std::string& path);
// Parses YAML text; `name` stands in for the file name in messages.
ConfigNode ParseYamlString(const std::string& text, const std::string& name);

}  // namespace hb
