#include "experiments/detect_command.h"

#include <unistd.h>

#include <filesystem>
#include <set>

#include "core/error.h"
#include "core/version.h"
#include "detectors/detections_h5.h"
#include "experiments/runner.h"
#include "experiments/synthetic_source.h"

namespace hb {

namespace fs = std::filesystem;

int DetectCommand(const std::string& config, const std::string& out_path, std::ostream& log) {
  const Plugins plugins = MakeBuiltinPlugins();
  const ExperimentSpec spec = LoadExperiment(config, plugins);
  const ExpandedExperiment expanded = ExpandTasks(spec, plugins);
  const TrialSource trials = MakeTrialSource();
  const bool has_sweep = !spec.sweep.empty();
  std::vector<StoredDetections> entries;
  std::set<std::string> done;
  for (const TaskSpec& t : expanded.tasks) {
    const ExperimentSpec& point = expanded.points[t.sweep_point];
    // Once per (trial, detector config): the tasks of every method share it.
    if (!done.insert(t.detections_id).second) continue;
    const std::string label = DetectorLabel(t, has_sweep);
    Trial trial;
    StoredDetections e;
    try {
      trial = trials(point, t);
      e.observations = DetectOnTrial(point, t, trial, plugins, &e.notes);
    } catch (const Error& err) {
      HB_THROW("detect: trial '", t.trial_id, "', detector '", label, "': ", err.what());
    }
    e.trial_id = t.trial_id;
    e.detector = label;
    e.cameras = trial.rig.Names();
    e.config_yaml = t.detections_config;
    log << "detect: " << t.trial_id << " " << label << ": " << e.observations.num_frames()
        << " frames x " << e.cameras.size() << " cameras\n";
    entries.push_back(std::move(e));
  }
  const std::string tmp = StrCat(out_path, ".tmp.", getpid());
  try {
    WriteDetectionsFile(tmp, StrCat(HandbenchVersion(), " (git ", GitRevision(), ")"), entries);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, out_path, ec);
  if (ec) {
    const std::string reason = ec.message();
    fs::remove(tmp, ec);
    HB_THROW(out_path, ": cannot move the finished file into place: ", reason);
  }
  log << "wrote " << entries.size() << " detections to " << out_path << "\n";
  return static_cast<int>(entries.size());
}

}  // namespace hb
