#pragma once

// YAML experiments (docs/architecture.md s.8, docs/yaml_reference.md): one file
// describes a whole comparison. ParseExperiment validates it against the same
// field lists that the plugins use; ExpandTasks turns it into tasks
// (trial x detector x method x sweep point), each with a stable id derived
// from its effective config.

#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/options.h"
#include "experiments/builtin_plugins.h"
#include "results/metrics.h"  // MetricsOptions: the `metrics:` block

namespace hb {

// Where the trials come from.
struct DataOptions {
  std::string source = "synthetic";  // synthetic (generated with ground truth) or recordings (docs/recordings.md)
  int subjects = 2;                  // synthetic: number of subjects
  int trials_per_subject = 1;        // synthetic: trials per subject and task
  std::vector<std::string> tasks = {"A"};  // synthetic: motion names (docs/synthetic.md)
  double duration_s = 10;            // synthetic: trial length, seconds
  double tremor_amplitude_deg = 0.2;  // synthetic: peak physiological tremor (8-12 Hz) per angle, degrees; 0 = none
  // synthetic: the generator's anatomy differs from the fitted model per
  // subject (synthetic/anatomy.h; docs/synthetic.md "Anatomy of the generator");
  // the default, so that methods are not tested in their own model's world
  // (false = the ideal world).
  bool anatomy_variation = true;
  double axis_tilt_sd_deg = 5;       // anatomy_variation: sd of each hinge axis tilt, degrees
  double joint_centre_sd_m = 0.0015; // anatomy_variation: sd of each hinge anchor displacement component, m
  double coupling_ratio_sd = 0;      // anatomy_variation: sd of the log factor on coupling slopes
  std::string anatomy_joints = "hand";  // anatomy_variation: hinges that vary: hand or all
  // synthetic: another MJCF as the generator (synthetic/generator.h; docs/synthetic.md
  // "A different model as generator"), relative to the experiment file; "" = the fitted model.
  std::string generator;
  std::string generator_map;         // generator: its map (keypoints, coordinates, base), YAML
  std::string rig = "flir8";         // synthetic: rig preset (flir8, ring) or a rig file
  int num_cameras = 8;               // synthetic ring preset: number of cameras
  double ring_radius_m = 2.0;        // ring preset: horizontal distance from the hand target, m
  double ring_height_m = 1.5;        // ring preset: camera height above the floor, m
  int image_width = 2048;            // ring preset: image width, px
  int image_height = 1536;           // ring preset: image height, px
  double focal_px = 1739.13;         // ring preset: focal length, px
  std::string lens_model;            // rig presets: mrcal lens model ("" = the preset's)
  double fps_hz = 30;                // frame rate, Hz (recordings: checked against the videos)
  // Recordings (source: recordings; paths resolved when the run loads a trial,
  // not at parse time, so an experiment on absent data still parses):
  std::string path;                  // recordings root, relative to the experiment file
  std::vector<std::string> trials;   // trial directories under path ([] = path is the one trial)
  std::string rig_file;              // rig file (core/rig_io.h formats), relative to the trial directory
  std::string rig_units = "auto";    // rig_file's unit: auto (its units key, else m), m, cm, mm
  std::string keypoints = "arm_hand_28";  // keypoint set: built-in name or YAML file (KeypointSet::FromConfig)
  std::vector<std::string> camera_names;  // rename the rig's cameras in order ([] = keep)
  std::string videos;                // video per camera, {camera} = name, relative to the trial ("" = none)
  std::string video_check = "error"; // video size or fps differs from the rig: error, warn or off

  void Check() const;
  static const OptionFields<DataOptions>& Fields();
};

// The data block of a task's effective config: every field of `d` except the
// other source's keys (a synthetic experiment's block has no recordings keys
// and back), so that task ids do not depend on keys that do not apply. Also
// the data block of the merged results' effective_config.
ConfigNode DataConfig(const DataOptions& d);

struct CompareOptions {
  // method, detector, or a sweep axis path (results/report.h Table2Options).
  std::string factor = "method";
  std::string baseline;             // level of the factor the others are compared against ("" = none)
  std::vector<std::string> tests = {"paired_t"};  // paired_t, wilcoxon, bootstrap
  std::string correction = "holm";  // holm or none
  std::vector<std::string> metrics; // metric columns ([] = the Table II defaults)
  void Check() const;
  static const OptionFields<CompareOptions>& Fields();
};

// One detector or method entry of the experiment.
struct PluginEntry {
  std::string name;     // label in results (unique within its list)
  std::string plugin;   // registry name
  ConfigNode options;   // the entry as written (name and plugin included)
  ConfigNode effective; // options after defaults, as the plugin sees them
  SourceMark mark;
};

// One axis of a sweep: a config path and its values.
struct SweepAxis {
  std::string path;                 // e.g. "detectors.0.epe_px"
  std::vector<ConfigNode> values;
  SourceMark mark;
};

struct ExperimentSpec {
  std::string file;  // where it was read from ("" for strings)
  std::string name;
  uint64_t seed = 0;
  DataOptions data;
  std::string model = "models/arm_hand_right.xml";  // MJCF, relative to the experiment file or cwd
  std::string marker_map;  // "" = the model's .map.yaml
  std::vector<PluginEntry> detectors;
  std::vector<PluginEntry> methods;
  MetricsOptions metrics;
  CompareOptions compare;
  std::vector<SweepAxis> sweep;
  ConfigNode root;  // the whole file as parsed
};

// Validates the whole tree: unknown keys (with file:line, the known keys and a
// "did you mean"), wrong types, unknown plugins, duplicate names, plugin
// options (through each plugin's own field list), sweep paths that do not
// exist. Throws hb::Error.
ExperimentSpec ParseExperiment(const ConfigNode& root, const Plugins& plugins);
ExperimentSpec LoadExperiment(const std::string& path, const Plugins& plugins);

// One unit of work.
struct TaskSpec {
  std::string id;           // 16 hex digits, FNV-1a 64 of `effective_config`
  int sweep_point = 0;      // index into the cartesian product of the sweep
  std::string sweep_label;  // "detectors.0.epe_px=2" ("" without a sweep)
  std::string trial_id;     // "<subject>_<task>_<k>"
  std::string subject;
  std::string task;
  int trial_index = 0;      // k (1-based) within subject and task
  const PluginEntry* detector = nullptr;  // points into `experiment`
  const PluginEntry* method = nullptr;
  std::string effective_config;  // YAML text: everything that determines the result
  // The parts of effective_config that determine the trial's data (experiment,
  // seed, data, model and its hashes, trial) and, with the detector, its
  // detections: built from the same structured config (each is a prefix of
  // effective_config), hashed for the trial-data and detections ids.
  // detections_config ends, for a detector that reads files (model weights,
  // detection files: Detector::ResourcePaths), with `detector_resources_hash`,
  // the content hash of those files (core/resource_hash.h), so that editing
  // one changes the detections id and the task id, and the runner detects
  // again.
  std::string trial_data_config;
  std::string detections_config;
  // What seeds the detector's random streams besides (experiment seed, trial):
  // the detector's plugin and effective options, not its label and not the
  // data block, so that the same detector on the same trial draws the same
  // numbers whatever else the data block or the experiment changes (common
  // random numbers across sweep points of data options, e.g. the realism
  // factors, and across experiments with more subjects).
  std::string detection_seed_config;
  // Built from the configs above by ExpandTasks (16 hex digits each, like
  // `id`): the identity of the trial's data, and of its detections (the data
  // file OUT/data/<detections_id>.h5 and the caches of a run).
  std::string trial_data_id;
  std::string detections_id;
  // The detector's seed (DetectorInput::seed): from (experiment seed, trial
  // id, detection_seed_config), not from its label or the data block
  // (docs/running.md "Determinism").
  uint64_t detection_seed = 0;
};

// The experiment at each sweep point (one element when there is no sweep).
struct ExpandedExperiment {
  std::vector<ExperimentSpec> points;
  std::vector<std::string> point_labels;
  std::vector<TaskSpec> tasks;  // in a fixed order: point, trial, detector, method
};
ExpandedExperiment ExpandTasks(const ExperimentSpec& spec, const Plugins& plugins);

// The directory of the experiment file, absolute ("" for an experiment
// parsed from a string): DetectorInput::config_dir.
std::string ExperimentConfigDir(const ExperimentSpec& point);

// The tasks of shard k of n (k in 1..n): every n-th task, starting at k-1.
std::vector<TaskSpec> ShardTasks(const std::vector<TaskSpec>& tasks, int k, int n);
// Parses "K/N"; throws naming the text and the rule 1 <= K <= N.
std::pair<int, int> ParseShard(const std::string& text);

// Resolves a path named in an experiment: absolute; else relative to the
// experiment file's directory; else to the working directory; else to the
// handbench source tree (so the shipped models/ are found from anywhere).
// Throws naming the path and the places tried.
std::string ResolveExperimentPath(const std::string& path, const std::string& experiment_file);

// The trial ids of `data.source: recordings`: the `trials` entries, or the
// last component of `path` when `trials` is empty. Throws naming the rule.
std::vector<std::string> RecordingTrialIds(const DataOptions& data);

// 64-bit FNV-1a of a text as 16 lowercase hex digits.
std::string StableId(const std::string& text);

}  // namespace hb
