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

// The data block: the keys of its source only. The other source's keys are
// refused when given (experiment.cc), so their defaults would only mislead.
ConfigNode EffectiveData(const DataOptions& d) {
  ConfigNode node = DataOptions::Fields().Dump(d);
  static const std::vector<std::string> recordings_keys = {
      "path", "trials", "rig_file", "keypoints", "camera_names", "videos", "video_check"};
  static const std::vector<std::string> synthetic_keys = {
      "subjects",    "trials_per_subject", "tasks",         "duration_s",
      "rig",         "num_cameras",        "ring_radius_m", "ring_height_m",
      "image_width", "image_height",       "focal_px",      "lens_model"};
  for (const std::string& key : d.source == "recordings" ? synthetic_keys : recordings_keys)
    node.Erase(key);
  return node;
}

}  // namespace

std::string EffectiveExperimentYaml(const ExperimentSpec& spec) {
  ConfigNode cfg = ConfigNode::Map();
  cfg.Set("name", ConfigNode::Scalar(spec.name));
  cfg.Set("seed", ConfigNode::Scalar(std::to_string(spec.seed)));
  cfg.Set("data", EffectiveData(spec.data));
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
