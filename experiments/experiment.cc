#include "experiments/experiment.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/input_limits.h"
#include "core/random.h"
#include "core/resource_hash.h"
#include "core/text_file.h"
#include "experiments/recordings_source.h"
#include "experiments/yaml_config.h"
#include "synthetic/motions.h"
#include "results/report.h"  // MetricColumn: compare.metrics

namespace hb {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------
// Option field lists
// ---------------------------------------------------------------------------

const OptionFields<DataOptions>& DataOptions::Fields() {
  static const auto* f =
      &(*new OptionFields<DataOptions>("DataOptions"))
           .Add("source", &DataOptions::source, "",
                "where trials come from: synthetic (generated, with ground truth) or recordings "
                "(files on disk, docs/recordings.md)",
                Rule::OneOf({"synthetic", "recordings"}))
           .Add("subjects", &DataOptions::subjects, "", "number of synthetic subjects",
                Rule::Range(1, 1000))
           .Add("trials_per_subject", &DataOptions::trials_per_subject, "",
                "trials per subject and task", Rule::Range(1, 1000))
           .Add("tasks", &DataOptions::tasks, "", "motion names (docs/synthetic.md)",
                Rule::NonEmpty())
           .Add("duration_s", &DataOptions::duration_s, "s", "trial length",
                Rule::Range(0, 3600, true, false))
           .Add("tremor_amplitude_deg", &DataOptions::tremor_amplitude_deg, "deg",
                "peak physiological tremor (8-12 Hz) per joint angle; 0 = none (docs/synthetic.md)",
                Rule::Range(0, 5))
           .Add("anatomy_variation", &DataOptions::anatomy_variation, "",
                "generate each subject with a varied copy of the model (tilted hinge axes, moved "
                "joint centres, varied couplings) that the fit cannot copy (docs/synthetic.md)")
           .Add("axis_tilt_sd_deg", &DataOptions::axis_tilt_sd_deg, "deg",
                "anatomy_variation: sd of each hinge axis tilt", Rule::Range(0, 30))
           .Add("joint_centre_sd_m", &DataOptions::joint_centre_sd_m, "m",
                "anatomy_variation: sd of each component of a hinge anchor's displacement",
                Rule::Range(0, 0.05))
           .Add("coupling_ratio_sd", &DataOptions::coupling_ratio_sd, "",
                "anatomy_variation: sd of the log factor on joint-coupling slopes",
                Rule::Range(0, 1))
           .Add("anatomy_joints", &DataOptions::anatomy_joints, "",
                "anatomy_variation: which hinges vary: hand (those that move hand keypoints "
                "only) or all", Rule::OneOf({"hand", "all"}))
           .Add("generator", &DataOptions::generator, "",
                "synthetic: an MJCF that generates the motion instead of the fitted model, "
                "relative to the experiment file (\"\" = the fitted model; docs/synthetic.md "
                "\"A different model as generator\")")
           .Add("generator_map", &DataOptions::generator_map, "",
                "generator: its map, a YAML file: keypoints -> sites or body origins, the fitted "
                "model's coordinates -> its joints, its base on the thorax (synthetic/generator.h)")
           .Add("rig", &DataOptions::rig, "", "rig preset (flir8, ring) or a rig file",
                Rule::NonEmpty())
           .Add("num_cameras", &DataOptions::num_cameras, "", "cameras of the ring preset",
                Rule::Range(2, 64))
           .Add("ring_radius_m", &DataOptions::ring_radius_m, "m",
                "ring preset: horizontal distance of the cameras from the hand target",
                Rule::Positive())
           .Add("ring_height_m", &DataOptions::ring_height_m, "m",
                "ring preset: camera height above the floor")
           .Add("image_width", &DataOptions::image_width, "px", "ring preset: image width",
                Rule::Range(16, 20000))
           .Add("image_height", &DataOptions::image_height, "px", "ring preset: image height",
                Rule::Range(16, 20000))
           .Add("focal_px", &DataOptions::focal_px, "px", "ring preset: focal length",
                Rule::Positive())
           .Add("lens_model", &DataOptions::lens_model, "",
                "rig presets: mrcal lens model, e.g. PINHOLE, OPENCV8 (\"\" = the preset's)")
           .Add("fps_hz", &DataOptions::fps_hz, "Hz",
                "frame rate (recordings: checked against the videos)",
                Rule::Range(0, 1000, true, false))
           .Add("path", &DataOptions::path, "",
                "recordings: root directory, relative to the experiment file (resolved at run "
                "time)")
           .Add("trials", &DataOptions::trials, "",
                "recordings: trial directories under path ([] = path is the one trial)")
           .Add("rig_file", &DataOptions::rig_file, "",
                "recordings: rig file (.toml, .cameramodel, .yml), relative to the trial directory")
           .Add("rig_units", &DataOptions::rig_units, "",
                "recordings: unit of the rig file's translations; auto = the file's own units "
                "key, metres when it has none (a units key that differs from m, cm or mm given "
                "here is an error)",
                Rule::OneOf({"auto", "m", "cm", "mm"}))
           .Add("keypoints", &DataOptions::keypoints, "",
                "recordings: keypoint set, a built-in name or a YAML file", Rule::NonEmpty())
           .Add("camera_names", &DataOptions::camera_names, "",
                "recordings: new names for the rig's cameras, in order ([] = keep)")
           .Add("videos", &DataOptions::videos, "",
                "recordings: video per camera, {camera} = camera name (\"\" = none)")
           .Add("video_check", &DataOptions::video_check, "",
                "recordings: a video whose size or fps differs from the rig is an error, a "
                "warning, or not checked",
                Rule::OneOf({"error", "warn", "off"}));
  return *f;
}

void DataOptions::Check() const {
  Fields().Check(*this);
  if (source == "synthetic") {
    const std::vector<std::string> known = MotionTaskNames();
    for (const std::string& task : tasks)
      if (std::find(known.begin(), known.end(), task) == known.end())
        HB_THROW("DataOptions::tasks: ", UnknownNameMessage("task", task, known),
                 " (docs/synthetic.md)");
  }
  // A trial of zero frames would run as an "ok" task with n = 0.
  if (source == "synthetic" && !(std::llround(duration_s * fps_hz) >= 1))
    HB_THROW("DataOptions::duration_s = ", duration_s, " (fps_hz = ", fps_hz,
             "). Violated constraint: duration_s * fps_hz >= 1 (a trial needs at least one "
             "frame)");
  // Ring-only keys set for another rig would be silently ignored: refuse.
  const DataOptions d;
  const std::pair<const char*, bool> ring_only[] = {
      {"num_cameras", num_cameras != d.num_cameras},
      {"ring_radius_m", ring_radius_m != d.ring_radius_m},
      {"ring_height_m", ring_height_m != d.ring_height_m},
      {"image_width", image_width != d.image_width},
      {"image_height", image_height != d.image_height},
      {"focal_px", focal_px != d.focal_px}};
  if (rig != "ring")
    for (const auto& [key, set] : ring_only)
      if (set)
        HB_THROW("DataOptions::", key, " is set but rig is '", rig,
                 "'. Violated constraint: ", key, " applies to rig: ring only");
  // Anatomy spreads without anatomy_variation would be silently ignored.
  if (!anatomy_variation) {
    const std::pair<const char*, bool> anatomy_only[] = {
        {"axis_tilt_sd_deg", axis_tilt_sd_deg != d.axis_tilt_sd_deg},
        {"joint_centre_sd_m", joint_centre_sd_m != d.joint_centre_sd_m},
        {"coupling_ratio_sd", coupling_ratio_sd != d.coupling_ratio_sd},
        {"anatomy_joints", anatomy_joints != d.anatomy_joints}};
    for (const auto& [key, set] : anatomy_only)
      if (set)
        HB_THROW("DataOptions::", key,
                 " is set but anatomy_variation is false. Violated constraint: ", key,
                 " applies to anatomy_variation: true only");
  }
  if (generator.empty() != generator_map.empty())
    HB_THROW("DataOptions::", generator.empty() ? "generator_map" : "generator",
             " is set but ", generator.empty() ? "generator" : "generator_map",
             " is not. Violated constraint: a generator needs its map (both or neither)");
  // Keys of the other source would be silently ignored: refuse.
  if (source == "recordings") {
    const std::pair<const char*, bool> synthetic_only[] = {
        {"subjects", subjects != d.subjects},
        {"trials_per_subject", trials_per_subject != d.trials_per_subject},
        {"tasks", tasks != d.tasks},
        {"duration_s", duration_s != d.duration_s},
        {"tremor_amplitude_deg", tremor_amplitude_deg != d.tremor_amplitude_deg},
        {"anatomy_variation", anatomy_variation != d.anatomy_variation},
        {"generator", !generator.empty()},
        {"rig", rig != d.rig},
        {"lens_model", !lens_model.empty()}};
    for (const auto& [key, set] : synthetic_only)
      if (set)
        HB_THROW("DataOptions::", key, " is set but source is 'recordings'. Violated constraint: ",
                 key, " applies to source: synthetic only (recordings use rig_file)");
    if (path.empty())
      HB_THROW("DataOptions::path is empty. Violated constraint: source: recordings needs path");
    if (rig_file.empty())
      HB_THROW("DataOptions::rig_file is empty. Violated constraint: source: recordings needs "
               "rig_file");
    RecordingTrialIds(*this);
    return;
  }
  const std::pair<const char*, bool> recordings_only[] = {
      {"path", !path.empty()},
      {"trials", !trials.empty()},
      {"rig_file", !rig_file.empty()},
      {"rig_units", rig_units != d.rig_units},
      {"keypoints", keypoints != d.keypoints},
      {"camera_names", !camera_names.empty()},
      {"videos", !videos.empty()},
      {"video_check", video_check != d.video_check}};
  for (const auto& [key, set] : recordings_only)
    if (set)
      HB_THROW("DataOptions::", key, " is set but source is '", source,
               "'. Violated constraint: ", key, " applies to source: recordings only");
  if (!lens_model.empty() && rig != "ring" && rig != "flir8")
    HB_THROW("DataOptions::lens_model = '", lens_model, "' but rig '", rig,
             "' is a file. Violated constraint: lens_model applies to the rig presets only");
}

const OptionFields<CompareOptions>& CompareOptions::Fields() {
  static const auto* f =
      &(*new OptionFields<CompareOptions>("CompareOptions"))
           .Add("factor", &CompareOptions::factor, "",
                "what is compared: method (Table II: rows = detectors), detector (rows = methods) or a "
                "sweep axis path (its values; rows = detector / method); pairs on trials with every other "
                "factor held equal")
           .Add("baseline", &CompareOptions::baseline, "",
                "the level of the factor the others are compared against: a method or detector name or "
                "a value of the swept path (\"\" = no comparison)")
           .Add("tests", &CompareOptions::tests, "", "paired tests to run",
                Rule::OneOf({"paired_t", "wilcoxon", "bootstrap"}))
           .Add("correction", &CompareOptions::correction, "",
                "multiple-comparison correction of the table's p-values: holm (one family per test and "
                "table, the uncorrected p beside it) or none",
                Rule::OneOf({"holm", "none"}))
           .Add("metrics", &CompareOptions::metrics, "",
                "metric columns by task metric name ([] = pixel_mpjpe_mm, the GC at 10 px and, with "
                "ground truth, true_mpjpe_hand_mm; docs/reports.md)");
  return *f;
}

std::vector<std::string> RecordingTrialIds(const DataOptions& data) {
  std::vector<std::string> ids = data.trials;
  if (ids.empty()) {
    const fs::path p = fs::path(data.path).lexically_normal();
    std::string last = p.filename().string();
    if (last.empty()) last = p.parent_path().filename().string();  // "dir/"
    if (last.empty() || last == "." || last == "..")
      HB_THROW("DataOptions::path = '", data.path, "' has no last component to name the trial. "
               "Violated constraint: name the trials in DataOptions::trials");
    ids.push_back(last);
  }
  std::set<std::string> seen;
  for (const std::string& id : ids) {
    if (id.empty() || id.find('/') != std::string::npos || id == "." || id == "..")
      HB_THROW("DataOptions::trials entry '", id,
               "'. Violated constraint: a trial is a directory name under path, without '/'");
    if (!seen.insert(id).second)
      HB_THROW("DataOptions::trials names '", id, "' twice. Violated constraint: unique trials");
  }
  return ids;
}

// The field list's OneOf rule checks each element of `tests`.
void CompareOptions::Check() const { Fields().Check(*this); }

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

std::string StableId(const std::string& text) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(HashName(text)));
  return buf;
}

std::string ResolveExperimentPath(const std::string& path, const std::string& experiment_file) {
  if (path.empty()) HB_THROW("empty path in experiment ", experiment_file);
  const fs::path p(path);
  if (p.is_absolute()) {
    if (!fs::exists(p)) HB_THROW(path, ": no such file");
    return path;
  }
  std::vector<fs::path> tried;
  if (!experiment_file.empty()) tried.push_back(fs::path(experiment_file).parent_path() / p);
  tried.push_back(fs::current_path() / p);
  tried.push_back(fs::path(HB_SOURCE_DIR) / p);
  for (const fs::path& t : tried)
    if (fs::exists(t)) return t.lexically_normal().string();
  std::vector<std::string> names;
  for (const fs::path& t : tried) names.push_back(t.string());
  HB_THROW(path, ": no such file (looked in ", Join(names, ", "), ")");
}

namespace {

const std::vector<std::string>& TopLevelKeys() {
  static const std::vector<std::string> keys = {"name",    "seed",    "data",    "model",
                                                "marker_map", "detectors", "methods", "metrics",
                                                "compare", "sweep"};
  return keys;
}

void CheckKeys(const ConfigNode& node, const std::vector<std::string>& known,
               const std::string& context) {
  for (const ConfigNode::Entry& e : node.entries())
    if (std::find(known.begin(), known.end(), e.key) == known.end())
      ThrowUnknownKey(e.key_mark.ToString(), context, e.key, known);
}

const ConfigNode& Require(const ConfigNode& map, const std::string& key, const std::string& what) {
  const ConfigNode* n = map.Find(key);
  if (!n || n->IsNull()) HB_THROW(map.Where(), ": ", what, " needs the key '", key, "'");
  return *n;
}

// Prefixes a plugin's own error with where its entry is, unless it already
// names a file.
[[noreturn]] void Rethrow(const SourceMark& mark, const Error& e) {
  const std::string msg = e.what();
  if (!mark.file.empty() && msg.rfind(mark.file, 0) == 0) throw e;
  HB_THROW(mark.ToString(), ": ", msg);
}

template <typename Registry>
std::vector<PluginEntry> ParsePlugins(const ConfigNode& root, const std::string& key,
                                      const Registry& registry) {
  const ConfigNode& list = Require(root, key, "an experiment");
  if (!list.IsSequence() || list.items().empty())
    HB_THROW(list.Where(), ": '", key, "' must be a non-empty list of {name, plugin, options...}");
  std::vector<PluginEntry> out;
  std::set<std::string> names;
  for (const ConfigNode& item : list.items()) {
    if (!item.IsMap())
      HB_THROW(item.Where(), ": each entry of '", key, "' is a map with name, plugin and options");
    PluginEntry e;
    e.mark = item.mark();
    e.name = ParseString(Require(item, "name", "a " + registry.family() + " entry"), "name");
    e.plugin = ParseString(Require(item, "plugin", "a " + registry.family() + " entry"), "plugin");
    if (e.name.empty() || e.name.find('/') != std::string::npos)
      HB_THROW(item.Where(), ": ", registry.family(), " name '", e.name,
               "' must be non-empty and contain no '/'");
    if (!names.insert(e.name).second)
      HB_THROW(item.Where(), ": ", registry.family(), " name '", e.name, "' is used twice");
    e.options = item;
    try {
      e.effective = registry.Get(e.plugin).effective(item);
    } catch (const Error& err) {
      Rethrow(item.Find("plugin")->mark(), err);
    }
    out.push_back(std::move(e));
  }
  return out;
}

template <typename Options>
Options ParseOptions(const ConfigNode* node) {
  Options o;
  if (node) Options::Fields().Apply(*node, &o);
  try {
    o.Check();
  } catch (const Error& e) {
    Rethrow(node ? node->mark() : SourceMark{}, e);
  }
  return o;
}

std::vector<std::string> SplitPath(const std::string& path) {
  std::vector<std::string> parts;
  std::stringstream ss(path);
  std::string part;
  while (std::getline(ss, part, '.')) parts.push_back(part);
  return parts;
}

bool IsIndex(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// Finds the node a sweep path addresses, creating the last key when its parent
// is a map (a plugin option left at its default is still sweepable; the
// plugin's own validation rejects unknown keys). Throws naming the segment.
ConfigNode* Resolve(ConfigNode* root, const SweepAxis& axis) {
  const std::vector<std::string> parts = SplitPath(axis.path);
  if (parts.empty()) HB_THROW(axis.mark.ToString(), ": empty sweep path");
  ConfigNode* cur = root;
  std::string walked;
  for (size_t i = 0; i < parts.size(); ++i) {
    const std::string& p = parts[i];
    const bool last = i + 1 == parts.size();
    if (cur->IsSequence()) {
      if (!IsIndex(p))
        HB_THROW(axis.mark.ToString(), ": sweep path '", axis.path, "': '", walked,
                 "' is a list, so '", p, "' must be an index 0..", cur->items().size() - 1);
      // Checked: a 30-digit index is "not an index", not std::out_of_range.
      const std::optional<int64_t> index =
          ParseInteger(p, 0, std::numeric_limits<int64_t>::max());
      const size_t k = index ? static_cast<size_t>(*index) : cur->items().size();
      if (k >= cur->items().size())
        HB_THROW(axis.mark.ToString(), ": sweep path '", axis.path, "': '", walked, "' has ",
                 cur->items().size(), " entries (indices 0..", cur->items().size() - 1, "), not ",
                 p);
      cur = &cur->mutable_items()[k];
    } else if (cur->IsMap()) {
      ConfigNode* next = cur->FindMutable(p);
      if (!next) {
        const bool top = i == 0;
        if (top || !last) {
          std::vector<std::string> known = top ? TopLevelKeys() : cur->Keys();
          std::string msg = StrCat(axis.mark.ToString(), ": sweep path '", axis.path, "': no key '",
                                   p, "'", walked.empty() ? "" : " in '" + walked + "'", ".");
          const std::string guess = ClosestMatch(p, known);
          if (!guess.empty()) msg += StrCat(" Did you mean '", guess, "'?");
          msg += StrCat(" Known: ", Join(known, ", "));
          throw Error(msg);
        }
        cur->Set(p, ConfigNode::Null(axis.mark), axis.mark);
        next = cur->FindMutable(p);
      }
      cur = next;
    } else {
      HB_THROW(axis.mark.ToString(), ": sweep path '", axis.path, "': '", walked,
               "' is a value, it has no '", p, "'");
    }
    walked += (walked.empty() ? "" : ".") + p;
  }
  return cur;
}

std::string ScalarText(const ConfigNode& n) {
  if (n.IsScalar()) return n.scalar();
  std::string y = n.ToYaml();
  while (!y.empty() && (y.back() == '\n' || y.front() == '\n')) {
    if (y.back() == '\n') y.pop_back();
    if (!y.empty() && y.front() == '\n') y.erase(0, 1);
  }
  return y;
}

// Content hash of a file named in the experiment (resolved like every path),
// so that task ids follow the model's bytes, not where the run starts from.
std::string FileHash(const std::string& path, const std::string& experiment_file) {
  // ReadTextFile: a directory is named as one (an ifstream reads it as "").
  return StableId(ReadTextFile(ResolveExperimentPath(path, experiment_file)));
}


ExperimentSpec ParseOne(const ConfigNode& root, const Plugins& plugins, bool with_sweep) {
  if (!root.IsMap())
    HB_THROW(root.Where(), ": an experiment is a map with keys ", Join(TopLevelKeys(), ", "));
  CheckKeys(root, TopLevelKeys(), "the experiment");
  ExperimentSpec spec;
  spec.file = root.mark().file;
  spec.root = root;
  spec.name = ParseString(Require(root, "name", "an experiment"), "name");
  spec.seed = ParseUint64(Require(root, "seed", "an experiment (results are reproducible from it)"),
                          "seed");
  spec.data = ParseOptions<DataOptions>(root.Find("data"));
  if (const ConfigNode* m = root.Find("model")) spec.model = ParseString(*m, "model");
  if (const ConfigNode* m = root.Find("marker_map")) spec.marker_map = ParseString(*m, "marker_map");
  spec.detectors = ParsePlugins(root, "detectors", plugins.detectors);
  spec.methods = ParsePlugins(root, "methods", plugins.methods);
  spec.metrics = ParseOptions<MetricsOptions>(root.Find("metrics"));
  spec.compare = ParseOptions<CompareOptions>(root.Find("compare"));
  const std::string compare_where = root.Find("compare") ? root.Find("compare")->Where() : spec.file;
  for (const std::string& m : spec.compare.metrics) {
    try {
      MetricColumn(m);
    } catch (const Error& e) {
      HB_THROW(compare_where, ": compare.metrics: ", e.what());
    }
  }
  const bool plugin_factor = spec.compare.factor == "method" || spec.compare.factor == "detector";
  if (!spec.compare.baseline.empty() && plugin_factor) {
    const bool by_method = spec.compare.factor == "method";
    std::vector<std::string> names;
    for (const PluginEntry& m : by_method ? spec.methods : spec.detectors) names.push_back(m.name);
    if (std::find(names.begin(), names.end(), spec.compare.baseline) == names.end())
      HB_THROW(compare_where, ": compare.baseline '", spec.compare.baseline, "' is not one of the experiment's ",
               by_method ? "methods" : "detectors", " (compare.factor: ", spec.compare.factor, "): ", Join(names, ", "));
  }
  if (with_sweep) {
    if (const ConfigNode* s = root.Find("sweep")) {
      if (!s->IsMap()) HB_THROW(s->Where(), ": 'sweep' is a map of config path -> list of values");
      for (const ConfigNode::Entry& e : s->entries()) {
        SweepAxis axis{e.key, {}, e.key_mark};
        if (axis.path.rfind("sweep", 0) == 0 || axis.path == "name" || axis.path == "seed")
          HB_THROW(e.key_mark.ToString(), ": sweep path '", axis.path, "' cannot be swept");
        if (e.value.IsSequence())
          axis.values = e.value.items();
        else
          HB_THROW(e.value.Where(), ": sweep '", axis.path, "' needs a list of values");
        if (axis.values.empty()) HB_THROW(e.value.Where(), ": sweep '", axis.path, "' is empty");
        ConfigNode probe = root;
        Resolve(&probe, axis);  // the path must exist
        spec.sweep.push_back(std::move(axis));
      }
    }
    if (!plugin_factor) {
      // A sweep axis as the factor: its values are the levels.
      const auto axis = std::find_if(spec.sweep.begin(), spec.sweep.end(),
                                     [&](const SweepAxis& a) { return a.path == spec.compare.factor; });
      std::vector<std::string> paths = {"method", "detector"};
      for (const SweepAxis& a : spec.sweep) paths.push_back(a.path);
      if (axis == spec.sweep.end())
        HB_THROW(compare_where, ": compare.factor '", spec.compare.factor,
                 "' is neither method, detector nor a sweep axis of the experiment. Allowed: ", Join(paths, ", "));
      std::vector<std::string> values;
      for (const ConfigNode& v : axis->values) values.push_back(ScalarText(v));
      if (!spec.compare.baseline.empty() &&
          std::find(values.begin(), values.end(), spec.compare.baseline) == values.end())
        HB_THROW(compare_where, ": compare.baseline '", spec.compare.baseline, "' is not a value of the sweep axis ",
                 axis->path, ": ", Join(values, ", "));
    }
  }
  return spec;
}

}  // namespace

ConfigNode DataConfig(const DataOptions& d) {
  ConfigNode node = DataOptions::Fields().Dump(d);
  static const std::vector<std::string> recordings_keys = {
      "path",      "trials",       "rig_file", "rig_units",
      "keypoints", "camera_names", "videos",   "video_check"};
  static const std::vector<std::string> synthetic_keys = {
      "subjects",     "trials_per_subject", "tasks",       "duration_s", "tremor_amplitude_deg",
      "anatomy_variation", "axis_tilt_sd_deg", "joint_centre_sd_m", "coupling_ratio_sd",
      "anatomy_joints", "generator", "generator_map", "rig",
      "num_cameras",  "ring_radius_m",      "ring_height_m", "image_width", "image_height",
      "focal_px",     "lens_model"};
  for (const std::string& key : d.source == "recordings" ? synthetic_keys : recordings_keys)
    node.Erase(key);
  // The anatomy spreads apply only with anatomy_variation (Check refuses them
  // otherwise): leave them out so that the ideal world's task ids do not
  // depend on them.
  // Without a generator the keys are left out: earlier task ids stay.
  if (d.generator.empty()) {
    node.Erase("generator");
    node.Erase("generator_map");
  }
  if (d.source != "recordings" && !d.anatomy_variation)
    for (const char* key :
         {"axis_tilt_sd_deg", "joint_centre_sd_m", "coupling_ratio_sd", "anatomy_joints"})
      node.Erase(key);
  return node;
}

ExperimentSpec ParseExperiment(const ConfigNode& root, const Plugins& plugins) {
  ExperimentSpec spec = ParseOne(root, plugins, true);
  // Every sweep point must parse too (a value of the wrong type, or a key
  // that the plugin does not know, is found now rather than mid-run).
  ExpandTasks(spec, plugins);
  return spec;
}

ExperimentSpec LoadExperiment(const std::string& path, const Plugins& plugins) {
  return ParseExperiment(LoadYamlFile(path), plugins);
}

namespace {

std::string WithoutFinalNewline(std::string s) {
  while (!s.empty() && s.back() == '\n') s.pop_back();
  return s;
}

// The experiment at each point of the sweep's cartesian product (last axis
// fastest), with the points' labels.
void ExpandSweep(const ExperimentSpec& spec, const Plugins& plugins, ExpandedExperiment* out) {
  size_t num_points = 1;
  for (const SweepAxis& a : spec.sweep) num_points *= a.values.size();
  if (num_points > 100000) HB_THROW(spec.file, ": the sweep has ", num_points, " points (max 100000)");
  for (size_t p = 0; p < num_points; ++p) {
    ConfigNode root = spec.root;
    root.Erase("sweep");
    std::string label;
    size_t rest = p;
    std::vector<size_t> idx(spec.sweep.size());
    for (size_t a = spec.sweep.size(); a-- > 0;) {
      idx[a] = rest % spec.sweep[a].values.size();
      rest /= spec.sweep[a].values.size();
    }
    for (size_t a = 0; a < spec.sweep.size(); ++a) {
      const SweepAxis& axis = spec.sweep[a];
      *Resolve(&root, axis) = axis.values[idx[a]];
      label += StrCat(label.empty() ? "" : ",", axis.path, "=", ScalarText(axis.values[idx[a]]));
    }
    out->points.push_back(ParseOne(root, plugins, false));
    out->points.back().file = spec.file;
    out->point_labels.push_back(label);
  }
}

struct TrialRef {
  std::string subject, task, id;
  int k;
};

// Trials: subject x task x k for synthetic data; one per directory for
// recordings (subject = trial id, task "recording").
std::vector<TrialRef> TrialRefs(const DataOptions& d) {
  std::vector<TrialRef> refs;
  if (d.source == "recordings") {
    for (const std::string& id : RecordingTrialIds(d)) refs.push_back({id, "recording", id, 1});
    return refs;
  }
  for (int s = 1; s <= d.subjects; ++s) {
    char subject[16];
    std::snprintf(subject, sizeof(subject), "s%02d", s);
    for (const std::string& task : d.tasks)
      for (int k = 1; k <= d.trials_per_subject; ++k)
        refs.push_back({subject, task, StrCat(subject, "_", task, "_", k), k});
  }
  return refs;
}

// What a sweep point's tasks share: the model files' hashes (editing a model
// invalidates its results).
struct PointHashes {
  std::string model, marker_map;
  // A generator's MJCF and map, "" without one. Absent files hash as
  // "missing": the config parses without ../shared, and its tasks fail when
  // they run.
  std::string generator;
};

PointHashes HashPointFiles(const ExperimentSpec& point) {
  PointHashes h;
  try {
    h.model = FileHash(point.model, point.file);
    if (!point.marker_map.empty()) h.marker_map = FileHash(point.marker_map, point.file);
  } catch (const Error& e) {
    const ConfigNode* m = point.root.Find("model");
    HB_THROW(m ? m->Where() : point.file, ": ", e.what());
  }
  const DataOptions& d = point.data;
  if (!d.generator.empty()) {
    for (const std::string* f : {&d.generator, &d.generator_map}) {
      std::string file_hash = "missing";
      try {
        file_hash = FileHash(*f, point.file);
      } catch (const Error&) {
      }
      h.generator += (h.generator.empty() ? "" : " ") + file_hash;
    }
  }
  return h;
}

// One task: its configs, each a prefix of the next (trial data, detections,
// the whole effective config), and the ids and seed built from them.
// `resources_hash` is the content hash of the files the detector reads, or
// nullptr for a detector that reads none (its tasks' ids are as before there
// were resource hashes).
TaskSpec MakeTask(const ExperimentSpec& point, int p, const std::string& label,
                  const TrialRef& ref, const PluginEntry& det, const std::string* resources_hash,
                  const PluginEntry& method, const PointHashes& hashes) {
  TaskSpec t;
  t.sweep_point = p;
  t.sweep_label = label;
  t.subject = ref.subject;
  t.task = ref.task;
  t.trial_index = ref.k;
  t.trial_id = ref.id;
  t.detector = &det;
  t.method = &method;
  ConfigNode cfg = ConfigNode::Map();
  cfg.Set("experiment", ConfigNode::Scalar(point.name));
  cfg.Set("seed", ConfigNode::Scalar(std::to_string(point.seed)));
  cfg.Set("data", DataConfig(point.data));
  cfg.Set("model", ConfigNode::Scalar(point.model));
  cfg.Set("model_hash", ConfigNode::Scalar(hashes.model));
  if (!point.marker_map.empty()) cfg.Set("marker_map_hash", ConfigNode::Scalar(hashes.marker_map));
  cfg.Set("marker_map", ConfigNode::Scalar(point.marker_map));
  if (!point.data.generator.empty())
    cfg.Set("generator_hash", ConfigNode::Scalar(hashes.generator));
  cfg.Set("trial", ConfigNode::Scalar(t.trial_id));
  t.trial_data_config = WithoutFinalNewline(cfg.ToYaml());
  ConfigNode dn = det.effective;
  {
    ConfigNode seed_key = dn;
    seed_key.Set("plugin", ConfigNode::Scalar(det.plugin));
    t.detection_seed_config = WithoutFinalNewline(seed_key.ToYaml());
  }
  dn.Set("name", ConfigNode::Scalar(det.name));
  dn.Set("plugin", ConfigNode::Scalar(det.plugin));
  cfg.Set("detector", dn);
  if (resources_hash) cfg.Set("detector_resources_hash", ConfigNode::Scalar(*resources_hash));
  t.detections_config = WithoutFinalNewline(cfg.ToYaml());
  ConfigNode mn = method.effective;
  mn.Set("name", ConfigNode::Scalar(method.name));
  mn.Set("plugin", ConfigNode::Scalar(method.plugin));
  cfg.Set("method", mn);
  cfg.Set("metrics", MetricsOptions::Fields().Dump(point.metrics));
  t.effective_config = cfg.ToYaml();
  t.id = StableId(t.effective_config);
  t.trial_data_id = StableId(t.trial_data_config);
  t.detections_id = StableId(t.detections_config);
  t.detection_seed =
      DeriveSeed(DeriveSeed(point.seed, t.trial_id), StableId(t.detection_seed_config));
  return t;
}

// Per trial, the content hash of the files each detector that reads files
// reads (model weights, detection files: the contents join the detections'
// key; docs/detectors.md "The files a detector reads are part of its
// detections' key"). A recording's rig and directory are passed when they can
// be read now (an absent recording hashes its paths as missing, and its tasks
// fail when they run). Each file is read once per expansion.
class ResourceHasher {
 public:
  ResourceHasher(const ExperimentSpec& point, const Plugins& plugins)
      : point_(point), config_dir_(ExperimentConfigDir(point)), readers_(point.detectors.size()) {
    for (size_t i = 0; i < point.detectors.size(); ++i) {
      auto det = plugins.detectors.Create(point.detectors[i].plugin, point.detectors[i].options);
      if (det->ReadsFiles()) readers_[i] = std::move(det);
    }
  }
  bool ReadsFiles(size_t detector) const { return readers_[detector] != nullptr; }
  std::string Hash(size_t detector, const std::string& trial_id) {
    if (trial_id != trial_id_) {
      trial_id_ = trial_id;
      rig_.reset();
      trial_dir_.clear();
      if (point_.data.source == "recordings") {
        try {
          trial_dir_ = RecordingTrialDir(point_, trial_id);
          rig_ = LoadRecordingRig(point_, trial_id);
        } catch (const Error&) {
        }
      }
    }
    DetectorInput in;
    in.rig = rig_ ? &*rig_ : nullptr;
    in.trial_id = trial_id;
    in.source_path = trial_dir_;
    in.config_dir = config_dir_;
    return ResourceHashHex(readers_[detector]->ResourcePaths(in), &cache_);
  }

 private:
  const ExperimentSpec& point_;
  std::string config_dir_;
  std::vector<std::unique_ptr<Detector>> readers_;
  ResourceHashCache cache_;
  std::string trial_id_;
  std::optional<Rig> rig_;
  std::string trial_dir_;
};

}  // namespace

ExpandedExperiment ExpandTasks(const ExperimentSpec& spec, const Plugins& plugins) {
  ExpandedExperiment out;
  ExpandSweep(spec, plugins, &out);
  for (size_t p = 0; p < out.points.size(); ++p) {
    const ExperimentSpec& point = out.points[p];
    const PointHashes hashes = HashPointFiles(point);
    ResourceHasher resources(point, plugins);
    for (const TrialRef& ref : TrialRefs(point.data)) {
      for (size_t di = 0; di < point.detectors.size(); ++di) {
        std::optional<std::string> resources_hash;
        if (resources.ReadsFiles(di)) resources_hash = resources.Hash(di, ref.id);
        for (const PluginEntry& method : point.methods)
          out.tasks.push_back(MakeTask(point, static_cast<int>(p), out.point_labels[p], ref,
                                       point.detectors[di],
                                       resources_hash ? &*resources_hash : nullptr, method,
                                       hashes));
      }
    }
  }
  // Two sweep points that produce the same task are the same task.
  std::set<std::string> seen;
  std::vector<TaskSpec> unique;
  for (TaskSpec& t : out.tasks)
    if (seen.insert(t.id).second) unique.push_back(std::move(t));
  out.tasks = std::move(unique);
  return out;
}

std::string ExperimentConfigDir(const ExperimentSpec& point) {
  if (point.file.empty()) return "";
  std::error_code ec;
  const fs::path dir = fs::path(point.file).parent_path();
  const fs::path absolute = fs::absolute(dir.empty() ? fs::path(".") : dir, ec);
  return (ec ? dir : absolute).lexically_normal().string();
}

std::vector<TaskSpec> ShardTasks(const std::vector<TaskSpec>& tasks, int k, int n) {
  HB_CHECK(n >= 1 && k >= 1 && k <= n);
  std::vector<TaskSpec> out;
  for (size_t i = k - 1; i < tasks.size(); i += n) out.push_back(tasks[i]);
  return out;
}

std::pair<int, int> ParseShard(const std::string& text) {
  const size_t slash = text.find('/');
  int k = 0, n = 0;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    size_t used = 0;
    k = std::stoi(text.substr(0, slash), &used);
    if (used != slash) throw std::invalid_argument("junk");
    const std::string ns = text.substr(slash + 1);
    n = std::stoi(ns, &used);
    if (used != ns.size()) throw std::invalid_argument("junk");
  } catch (const std::exception&) {
    HB_THROW("--shard '", text, "' is not K/N (e.g. 2/4)");
  }
  if (n < 1 || k < 1 || k > n) HB_THROW("--shard ", text, ": need 1 <= K <= N");
  return {k, n};
}

}  // namespace hb
