#include "experiments/run_commands.h"

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <tuple>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/text_file.h"
#include "core/random.h"
#include "core/version.h"
#include "experiments/effective_config.h"
#include "experiments/runner.h"
#include "experiments/synthetic_source.h"
#include "experiments/yaml_config.h"
#include "synthetic/motions.h"
#include "synthetic/render.h"

#include <mujoco/mujoco.h>
#include <cmath>

namespace hb {

namespace fs = std::filesystem;

// Renders one synthetic trial for `handbench synth --render` (defined below).
void RenderSyntheticTrial(const ExperimentSpec& point, const Trial& trial,
                          const SynthRenderOptions& render, std::ostream& log);

namespace {

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) HB_THROW(path, ": cannot open file for reading");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Records which experiment a run directory belongs to.
void RecordExperiment(const std::string& out_dir, const std::string& text,
                      const std::string& source_path) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) HB_THROW(out_dir, ": cannot create output directory: ", ec.message());
  WriteTextFileAtomically(out_dir + "/experiment.yaml", text);
  WriteTextFileAtomically(out_dir + "/experiment.path", source_path + "\n");
}

int Run(const std::string& text, const std::string& source_path, const std::string& out_dir,
        int jobs, const std::string& shard, std::ostream& log) {
  const Plugins plugins = MakeBuiltinPlugins();
  const ExperimentSpec spec = ParseExperiment(ParseYamlString(text, source_path), plugins);
  RunOptions o;
  o.out_dir = out_dir;
  o.jobs = jobs;
  if (!shard.empty()) std::tie(o.shard_k, o.shard_n) = ParseShard(shard);
  RecordExperiment(out_dir, text, source_path);
  const RunSummary s = RunExperiment(spec, plugins, MakeTrialSource(), MakeModelSource(), o, log);
  if (!s.combined_path.empty()) {
    log << "results: " << s.combined_path << "\n";
    PrintRunTable(s.combined_path, std::cout);
  }
  return s.failed > 0 ? 3 : 0;
}

}  // namespace

void PrintRunTable(const std::string& results_path, std::ostream& out) {
  const ResultFile f = ResultFile::Open(results_path);
  // (detector, method) in first-seen order -> metric -> values over trials.
  struct Row {
    std::string detector, method, sweep;
    int failed = 0;
    int not_converged = 0;
    std::map<std::string, std::vector<double>> values;
  };
  std::vector<Row> rows;
  for (const std::string& id : f.TaskIds()) {
    const TaskRecord r = f.ReadTaskRecord(id);
    auto it = std::find_if(rows.begin(), rows.end(), [&](const Row& row) {
      return row.detector == r.detector && row.method == r.method;
    });
    if (it == rows.end()) {
      rows.push_back({r.detector, r.method, r.sweep_label, 0, 0, {}});
      it = rows.end() - 1;
    }
    if (r.status != "ok") ++it->failed;
    if (r.status == "ok" && !r.converged()) ++it->not_converged;
    for (const auto& [name, value] : r.metrics) it->values[name].push_back(value);
  }
  std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
    return std::tie(a.detector, a.method) < std::tie(b.detector, b.method);
  });
  const std::vector<std::string> columns = {"gc_10px", "pixel_mpjpe_mm", "true_mpjpe_hand_mm"};
  bool sweep = false;
  for (const Row& row : rows) sweep = sweep || !row.sweep.empty();
  out << "\n| detector | method |" << (sweep ? " sweep point |" : "")
      << " n | failed | not conv. |";
  for (const std::string& c : columns) out << " " << c << " |";
  out << "\n|---|---|" << (sweep ? "---|" : "") << "---|---|---|";
  for (size_t i = 0; i < columns.size(); ++i) out << "---|";
  out << "\n";
  char buf[64];
  for (const Row& row : rows) {
    size_t n = 0;
    for (const auto& [name, v] : row.values) n = std::max(n, v.size());
    out << "| " << row.detector << " | " << row.method << " |";
    if (sweep) out << " " << row.sweep << " |";
    out << " " << n << " | " << row.failed << " | " << row.not_converged << " |";
    for (const std::string& c : columns) {
      auto it = row.values.find(c);
      if (it == row.values.end() || it->second.empty()) {
        out << " - |";
        continue;
      }
      double sum = 0;
      for (double v : it->second) sum += v;
      std::snprintf(buf, sizeof(buf), " %.3f |", sum / it->second.size());
      out << buf;
    }
    out << "\n";
  }
  out << "(means over trials; not conv. = tasks whose fit stopped without meeting its convergence "
         "test; docs/metrics.md defines each metric)\n";
}

ExperimentSpec LoadRunExperiment(const std::string& out_dir, const Plugins& plugins) {
  const std::string yaml = out_dir + "/experiment.yaml";
  if (!fs::exists(yaml))
    HB_THROW(out_dir, ": not a handbench run directory (no experiment.yaml; run `handbench run "
             "CONFIG -o ", out_dir, "` first)");
  std::string source = ReadText(out_dir + "/experiment.path");
  while (!source.empty() && (source.back() == '\n' || source.back() == '\r')) source.pop_back();
  return ParseExperiment(ParseYamlString(ReadText(yaml), source), plugins);
}

int RunExperimentCommand(const std::string& config, const std::string& out_dir, int jobs,
                         const std::string& shard, std::ostream& log) {
  const std::string text = ReadText(config);
  return Run(text, fs::absolute(config).lexically_normal().string(), out_dir, jobs, shard, log);
}

int StatusCommand(const std::string& out_dir, std::ostream& out) {
  const Plugins plugins = MakeBuiltinPlugins();
  const RunStatus s = InspectRun(LoadRunExperiment(out_dir, plugins), plugins, out_dir);
  PrintRunStatus(s, out);
  return s.done.size() == static_cast<size_t>(s.total) ? 0 : 3;
}

int MergeCommand(const std::string& out_dir, std::ostream& log) {
  const Plugins plugins = MakeBuiltinPlugins();
  const ExperimentSpec spec = LoadRunExperiment(out_dir, plugins);
  MergeRun(spec, plugins, out_dir, log);
  const RunStatus s = InspectRun(spec, plugins, out_dir);
  return s.done.size() == static_cast<size_t>(s.total) ? 0 : 3;
}

void SynthCommand(const std::string& config, const std::string& out_path,
                  const SynthRenderOptions& render, std::ostream& log) {
  const Plugins plugins = MakeBuiltinPlugins();
  const ExperimentSpec spec = LoadExperiment(config, plugins);
  const ExpandedExperiment expanded = ExpandTasks(spec, plugins);
  const TrialSource trials = MakeTrialSource();
  const bool has_sweep = !spec.sweep.empty();
  // One trial per (point, trial id); every detector of the point on it.
  // Through a temporary file that a failure removes (no .tmp left behind).
  AtomicWrite(out_path, [&](ResultFile& out) {
    out.WriteMeta({spec.root.ToYaml(), spec.seed, StrCat(HandbenchVersion(), " (git ",
                   GitRevision(), ")"), DependencyVersions(), "dataset"});
    out.WriteEffectiveConfig(EffectiveExperimentYaml(spec));
    bool rig_written = false;
    std::set<std::string> done_trials, done_detections;
    for (const TaskSpec& t : expanded.tasks) {
      const ExperimentSpec& point = expanded.points[t.sweep_point];
      const std::string trial_key = t.trial_data_id;
      const std::string det_key = t.detections_id;
      if (done_detections.count(det_key)) continue;
      Trial trial = trials(point, t);
      if (!rig_written) {
        out.WriteRig(trial.rig);
        rig_written = true;
      }
      if (!done_trials.count(trial_key)) {
        out.WriteTrial(trial);
        done_trials.insert(trial_key);
        if (!render.dir.empty()) RenderSyntheticTrial(point, trial, render, log);
      }
      const Observations2D obs = DetectOnTrial(point, t, trial, plugins);
      out.WriteObservations(t.trial_id, DetectorLabel(t, has_sweep), obs);
      done_detections.insert(det_key);
      log << "synth: " << t.trial_id << " " << DetectorLabel(t, has_sweep) << "\n";
    }
  });
  log << "wrote " << out_path << "\n";
}

void RenderSyntheticTrial(const ExperimentSpec& point, const Trial& trial,
                          const SynthRenderOptions& render, std::ostream& log) {
  // The render poses the fitted model with the ground truth's joint angles,
  // which with a generator are another model's motion (NaN where it lacks one).
  if (!point.data.generator.empty())
    HB_THROW("synth --render: data.generator is set ('", point.data.generator,
             "'); rendering draws the fitted model, not the generator: render without a "
             "generator or leave out --render");
  const LoadedModel loaded = LoadExperimentModel(point);
  const GroundTruth& gt = *trial.ground_truth;
  const Eigen::VectorXd scales = Eigen::Map<const Eigen::VectorXd>(gt.scales.data(), gt.scales.size());
  std::unique_ptr<mjModel, void (*)(mjModel*)> scaled(loaded.model->ScaledMjModel(scales),
                                                      mj_deleteModel);
  const int T = gt.keypoints_in_world.num_frames();
  const std::vector<double> qpos = QposFromCoordinates(scaled.get(), gt.joint_names, gt.joint_angles, T);
  const size_t nq = qpos.size() / std::max(T, 1);
  std::vector<std::vector<double>> frames;
  for (int t = 0; t < T; ++t) frames.emplace_back(qpos.begin() + t * nq, qpos.begin() + (t + 1) * nq);
  RenderOptions ro;
  ro.scale_down = render.scale_down;
  ro.every_nth_frame = render.every_nth_frame;
  ro.video_fps_hz = point.data.fps_hz / render.every_nth_frame;
  const RenderTrialSummary s =
      RenderTrial(scaled.get(), frames, trial.rig, render.dir + "/" + trial.id, ro);
  log << "render: " << trial.id << ": " << s.frames_rendered << " frames x " << trial.rig.size()
      << " cameras in " << FormatDouble(std::round(s.seconds * 10) / 10) << " s -> " << render.dir
      << "/" << trial.id << "\n";
}

int QuickstartCommand(const std::string& out_dir, int jobs, std::ostream& log) {
  // Relative paths of the embedded file resolve against the source tree.
  const std::string source = (fs::path(HB_SOURCE_DIR) / "experiments/configs/quickstart.yaml").string();
  return Run(QuickstartYaml(), source, out_dir, jobs, "", log);
}

}  // namespace hb
