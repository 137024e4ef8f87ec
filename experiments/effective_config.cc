#include "experiments/effective_config.h"

#include <vector>

#include "core/config.h"

namespace hb {

namespace {

// The plugin entry with every option: name and plugin first, then the
// plugin's effective options in its field order.
ConfigNode EffectiveEntry(const PluginEntry& entry) {
  ConfigNode out = ConfigNode::Map();
  out.Set("name", ConfigNode::Scalar(entry.name));
  out.Set("plugin", ConfigNode::Scalar(entry.plugin));
  if (entry.effective.IsMap()) {
    for (const ConfigNode::Entry& e : entry.effective.entries()) {
      if (e.key != "name" && e.key != "plugin") out.Set(e.key, e.value);
    }
  }
  return out;
}

ConfigNode EffectiveList(const std::vector<PluginEntry>& entries) {
  ConfigNode list = ConfigNode::Sequence();
  for (const PluginEntry& e : entries) list.Append(EffectiveEntry(e));
  return list;
}

}  // namespace

std::string EffectiveExperimentYaml(const ExperimentSpec& spec) {
  ConfigNode cfg = ConfigNode::Map();
  cfg.Set("name", ConfigNode::Scalar(spec.name));
  cfg.Set("seed", ConfigNode::Scalar(std::to_string(spec.seed)));
  cfg.Set("data", DataConfig(spec.data));
  cfg.Set("model", ConfigNode::Scalar(spec.model));
  cfg.Set("marker_map", ConfigNode::Scalar(spec.marker_map));
  cfg.Set("detectors", EffectiveList(spec.detectors));
  cfg.Set("methods", EffectiveList(spec.methods));
  cfg.Set("metrics", MetricsOptions::Fields().Dump(spec.metrics));
  cfg.Set("compare", CompareOptions::Fields().Dump(spec.compare));
  if (spec.root.IsMap()) {
    if (const ConfigNode* sweep = spec.root.Find("sweep")) cfg.Set("sweep", *sweep);
  }
  return cfg.ToYaml();
}

}  // namespace hb
