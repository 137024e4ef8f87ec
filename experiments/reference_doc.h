#pragma once

// docs/yaml_reference.md, generated from the same field lists the parser
// uses (so the reference cannot drift from the code: a test compares the
// committed file with this output). `handbench doc yaml` prints it.

#include <string>

#include "experiments/builtin_plugins.h"

namespace hb {

std::string YamlReferenceMarkdown(const Plugins& plugins);

}  // namespace hb
