#include "experiments/synthetic_source.h"

#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>

#include "core/error.h"
#include "core/random.h"
#include "core/rig_io.h"
#include "experiments/model_commands.h"
#include "experiments/recordings_source.h"
#include "experiments/yaml_config.h"
#include "synthetic/rigs.h"
#include "synthetic/trial.h"

namespace hb {

namespace fs = std::filesystem;

LoadedModel LoadExperimentModel(const ExperimentSpec& point) {
  const std::string model_path = ResolveExperimentPath(point.model, point.file);
  const std::string map_path = point.marker_map.empty()
                                   ? DefaultMarkerMapPath(model_path)
                                   : ResolveExperimentPath(point.marker_map, point.file);
  LoadedModel out;
  out.map = MarkerMap::FromConfig(LoadYamlFile(map_path));
  out.model = std::make_shared<const KinematicModel>(KinematicModel::Load(model_path, out.map));
  return out;
}

Rig ExperimentRig(const ExperimentSpec& point) {
  const DataOptions& d = point.data;
  const std::vector<std::string> presets = RigPresetNames();
  if (std::find(presets.begin(), presets.end(), d.rig) != presets.end()) {
    RigPresetOptions o;
    o.preset = d.rig;
    o.fps_hz = d.fps_hz;
    o.lens_model = d.lens_model;
    if (d.rig == "ring") {
      o.num_cameras = d.num_cameras;
      o.radius_m = d.ring_radius_m;
      o.height_m = d.ring_height_m;
      o.width = d.image_width;
      o.height = d.image_height;
      o.focal_px = d.focal_px;
    }
    o.seed = DeriveSeed(point.seed, "rig");
    return MakeRig(o).rig;
  }
  // Errors name the experiment file too: the rig file is one of its keys.
  try {
    const std::string path = ResolveExperimentPath(d.rig, point.file);
    const Rig rig = ReadRig(path);
    for (const std::string& w : RequirePlausibleRig(rig, path))
      std::cerr << "handbench: warning: data.rig: " << w << "\n";
    return rig;
  } catch (const Error& e) {
    HB_THROW(point.file.empty() ? "" : point.file + ": ", "data.rig: ", e.what());
  }
}

namespace {

// Models and rigs are the same for every trial of a sweep point: load once.
struct SourceCache {
  std::mutex mutex;
  std::map<std::string, std::shared_ptr<LoadedModel>> models;
  std::map<std::string, std::shared_ptr<Rig>> rigs;
  std::map<std::string, std::shared_ptr<Generator>> generators;
};

std::string PointKey(const ExperimentSpec& point) {
  return point.file + "|" + point.model + "|" + point.marker_map + "|" +
         DataOptions::Fields().Dump(point.data).ToYaml() + std::to_string(point.seed);
}

std::shared_ptr<LoadedModel> CachedModel(SourceCache* cache, const ExperimentSpec& point) {
  std::lock_guard<std::mutex> lock(cache->mutex);
  auto& m = cache->models[point.file + "|" + point.model + "|" + point.marker_map];
  if (!m) m = std::make_shared<LoadedModel>(LoadExperimentModel(point));
  return m;
}

std::shared_ptr<Rig> CachedRig(SourceCache* cache, const ExperimentSpec& point) {
  std::lock_guard<std::mutex> lock(cache->mutex);
  auto& r = cache->rigs[PointKey(point)];
  if (!r) r = std::make_shared<Rig>(ExperimentRig(point));
  return r;
}

// The generator of a sweep point (data.generator), loaded once; errors name
// the experiment file and the key.
std::shared_ptr<Generator> CachedGenerator(SourceCache* cache, const ExperimentSpec& point,
                                           const KinematicModel& fit) {
  std::lock_guard<std::mutex> lock(cache->mutex);
  const DataOptions& d = point.data;
  auto& g = cache->generators[point.file + "|" + point.model + "|" + point.marker_map + "|" +
                              d.generator + "|" + d.generator_map];
  if (!g) {
    const std::string prefix = point.file.empty() ? "" : point.file + ": ";
    std::string mjcf, map_path;
    try {
      mjcf = ResolveExperimentPath(d.generator, point.file);
    } catch (const Error& e) {
      HB_THROW(prefix, "data.generator: ", e.what());
    }
    try {
      map_path = ResolveExperimentPath(d.generator_map, point.file);
    } catch (const Error& e) {
      HB_THROW(prefix, "data.generator_map: ", e.what());
    }
    g = std::make_shared<Generator>(
        Generator::Load(mjcf, GeneratorMap::FromConfig(LoadYamlFile(map_path)), fit));
  }
  return g;
}

}  // namespace

TrialSource MakeTrialSource() {
  auto cache = std::make_shared<SourceCache>();
  return [cache](const ExperimentSpec& point, const TaskSpec& task) {
    if (point.data.source == "recordings") {
      RecordingTrial loaded = LoadRecordingTrial(point, task.trial_id);
      for (const std::string& w : loaded.warnings) std::cerr << "handbench: warning: " << w << "\n";
      return std::move(loaded.trial);
    }
    if (point.data.source != "synthetic")
      HB_THROW("data.source '", point.data.source, "' is not supported");
    const auto loaded = CachedModel(cache.get(), point);
    const auto rig = CachedRig(cache.get(), point);
    SyntheticTrialOptions o;
    o.trial_id = task.trial_id;
    o.subject_id = task.subject;
    o.subject_index = std::stoi(task.subject.substr(1)) - 1;
    o.trial_index = task.trial_index;
    o.seed = point.seed;
    o.motion.task = task.task;
    o.motion.duration_s = point.data.duration_s;
    o.motion.fps_hz = point.data.fps_hz;
    o.motion.tremor_amplitude_deg = point.data.tremor_amplitude_deg;
    o.anatomy.enabled = point.data.anatomy_variation;
    o.anatomy.axis_tilt_sd_deg = point.data.axis_tilt_sd_deg;
    o.anatomy.joint_centre_sd_m = point.data.joint_centre_sd_m;
    o.anatomy.coupling_ratio_sd = point.data.coupling_ratio_sd;
    o.anatomy.joints = point.data.anatomy_joints;
    std::shared_ptr<Generator> generator;
    if (!point.data.generator.empty()) {
      generator = CachedGenerator(cache.get(), point, *loaded->model);
      o.generator = generator.get();
    }
    SyntheticTrial generated = GenerateSyntheticTrial(*loaded->model, loaded->map, *rig, o);
    for (const std::string& w : generated.warnings)
      std::cerr << "handbench: warning: " << w << "\n";
    return std::move(generated.trial);
  };
}

ModelSource MakeModelSource() {
  auto cache = std::make_shared<SourceCache>();
  return [cache](const ExperimentSpec& point) -> std::shared_ptr<const KinematicModel> {
    return CachedModel(cache.get(), point)->model;
  };
}

}  // namespace hb
