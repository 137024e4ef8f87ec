#pragma once

// The composition root: the one place that knows every built-in plugin
// (docs/architecture.md s.6). A new detector or method is one file plus one line here
// (docs/adding_a_method.md).

#include "core/plugins.h"

namespace hb {

void RegisterBuiltinDetectors(DetectorRegistry* registry);
void RegisterBuiltinMethods(MethodRegistry* registry);

// Registries filled with every built-in plugin.
struct Plugins {
  DetectorRegistry detectors{"detector"};
  MethodRegistry methods{"method"};
};
Plugins MakeBuiltinPlugins();

}  // namespace hb
