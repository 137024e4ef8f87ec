// The only file that includes CLI11 (slow to compile; docs/dependencies.md).
#include "experiments/cli.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>
#include <new>
#include <thread>

#include "core/error.h"
#include "core/rig_io.h"
#include "experiments/calibrate_command.h"
#include "experiments/commands.h"
#include "experiments/compare_command.h"
#include "experiments/confidence_fit.h"
#include "experiments/detect_command.h"
#include "experiments/detector_stats_commands.h"
#include "experiments/export_command.h"
#include "experiments/model_commands.h"
#include "experiments/reference_doc.h"
#include "experiments/report_commands.h"
#include "experiments/run_commands.h"
#include "experiments/slurm.h"

namespace hb {

namespace {

// Each Add*Command function declares one subcommand and sets `action` when it
// is chosen; RunCli parses, then runs the chosen action.
using Action = std::function<void()>;

void AddVersionCommand(CLI::App& app, Action* action) {
  CLI::App* cmd = app.add_subcommand("version", "Print version, git revision and dependency versions");
  cmd->callback([action] { *action = [] { PrintVersion(std::cout); }; });
}

void AddListCommand(CLI::App& app, Action* action) {
  CLI::App* cmd = app.add_subcommand(
      "list",
      "List every registered detector and method with its options and defaults, and the "
      "built-in keypoint sets");
  cmd->callback([action] {
    *action = [] { PrintPluginList(MakeBuiltinPlugins(), std::cout); };
  });
}

void AddDocCommands(CLI::App& app, Action* action) {
  CLI::App* doc = app.add_subcommand("doc", "Print generated reference documentation");
  doc->require_subcommand(1);
  CLI::App* yaml = doc->add_subcommand("yaml", "The YAML reference (docs/yaml_reference.md)");
  yaml->callback([action] {
    *action = [] { std::cout << YamlReferenceMarkdown(MakeBuiltinPlugins()); };
  });
}

void AddRigCommands(CLI::App& app, Action* action) {
  CLI::App* rig = app.add_subcommand("rig", "Inspect and convert camera rig files");
  rig->require_subcommand(1);
  const std::string formats = Join(RigFormatNames(), ", ");

  auto show_file = std::make_shared<std::string>();
  auto show_format = std::make_shared<std::string>("auto");
  CLI::App* show = rig->add_subcommand(
      "show", "Cameras, lens models, image sizes, positions and baselines of a rig file");
  show->add_option("FILE", *show_file, "rig file (.cameramodel, directory of them, .toml, .yml)")
      ->required();
  show->add_option("--format", *show_format, "rig format: " + formats)->capture_default_str();
  const std::string units_help = "unit of the file's translations: " + Join(RigUnitNames(), ", ") +
                                 " (auto = the file's own units key, else metres)";
  auto show_units = std::make_shared<std::string>("auto");
  show->add_option("--units", *show_units, units_help)->capture_default_str();
  show->callback(
      [=] { *action = [=] { RigShow(*show_file, *show_format, std::cout, *show_units); }; });

  auto in = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto in_format = std::make_shared<std::string>("auto");
  auto out_format = std::make_shared<std::string>("auto");
  CLI::App* convert = rig->add_subcommand("convert", "Convert a rig between file formats");
  convert->add_option("IN", *in, "input rig file")->required();
  convert->add_option("OUT", *out, "output rig file (format from its extension)")->required();
  convert->add_option("--from", *in_format, "input format: " + formats)->capture_default_str();
  convert->add_option("--to", *out_format, "output format: " + formats)->capture_default_str();
  auto convert_units = std::make_shared<std::string>("auto");
  convert->add_option("--units", *convert_units, units_help + "; OUT is in metres")
      ->capture_default_str();
  convert->callback([=] {
    *action = [=] { RigConvert(*in, *in_format, *out, *out_format, std::cout, *convert_units); };
  });
}

void AddModelCommands(CLI::App& app, Action* action) {
  CLI::App* model = app.add_subcommand("model", "Inspect a kinematic model (MJCF + marker map)");
  model->require_subcommand(1);
  auto info_file = std::make_shared<std::string>();
  auto info_map = std::make_shared<std::string>();
  CLI::App* info = model->add_subcommand(
      "info", "Coordinates, limits, couplings, scale groups, markers and segment lengths");
  info->add_option("FILE", *info_file, "MJCF model file")->required();
  info->add_option("--map", *info_map, "marker map YAML (default: FILE with .xml -> .map.yaml)");
  info->callback([=] { *action = [=] { ModelInfo(*info_file, *info_map, std::cout); }; });

  auto pose_file = std::make_shared<std::string>();
  auto pose_map = std::make_shared<std::string>();
  auto sets = std::make_shared<std::vector<std::string>>();
  auto scales = std::make_shared<std::vector<std::string>>();
  CLI::App* pose = model->add_subcommand("pose", "Marker positions in world for a pose");
  pose->add_option("FILE", *pose_file, "MJCF model file")->required();
  pose->add_option("--map", *pose_map, "marker map YAML (default: FILE with .xml -> .map.yaml)");
  pose->add_option("--set", *sets, "coordinate=value (degrees for angles, metres for translations)");
  pose->add_option("--scale", *scales, "scale_group=factor");
  pose->callback([=] {
    *action = [=] { ModelPose(*pose_file, *pose_map, *sets, *scales, std::cout); };
  });
}

// Subcommands whose exit status carries meaning (3 = finished with failed or
// missing tasks) store it in *status.
void AddRunCommands(CLI::App& app, Action* action, int* status) {
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());

  auto config = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>("handbench_out");
  auto jobs = std::make_shared<int>(static_cast<int>(hw));
  auto shard = std::make_shared<std::string>();
  CLI::App* run = app.add_subcommand(
      "run", "Run an experiment: tasks in parallel, resumable, merged into OUT/results.h5");
  run->add_option("CONFIG", *config, "experiment YAML (docs/yaml_reference.md)")->required();
  run->add_option("-o,--out", *out, "output directory")->capture_default_str();
  run->add_option("-j,--jobs", *jobs, "tasks run at once")->capture_default_str();
  run->add_option("--shard", *shard, "run only shard K/N of the tasks (e.g. 2/4)");
  run->callback([=] {
    *action = [=] { *status = RunExperimentCommand(*config, *out, *jobs, *shard, std::cerr); };
  });

  auto q_out = std::make_shared<std::string>("quickstart_out");
  auto q_jobs = std::make_shared<int>(static_cast<int>(hw));
  CLI::App* quick = app.add_subcommand(
      "quickstart", "Run the embedded default experiment (experiments/configs/quickstart.yaml)");
  quick->add_option("-o,--out", *q_out, "output directory")->capture_default_str();
  quick->add_option("-j,--jobs", *q_jobs, "tasks run at once")->capture_default_str();
  quick->callback([=] { *action = [=] { *status = QuickstartCommand(*q_out, *q_jobs, std::cerr); }; });

  auto s_dir = std::make_shared<std::string>();
  CLI::App* st = app.add_subcommand("status", "Tasks done, failed and missing in a run directory");
  st->add_option("OUT_DIR", *s_dir, "run directory")->required();
  st->callback([=] { *action = [=] { *status = StatusCommand(*s_dir, std::cout); }; });

  auto m_dir = std::make_shared<std::string>();
  CLI::App* merge = app.add_subcommand(
      "merge", "Merge task results (e.g. of shards) into OUT_DIR/results.h5");
  merge->add_option("OUT_DIR", *m_dir, "run directory")->required();
  merge->callback([=] { *action = [=] { *status = MergeCommand(*m_dir, std::cerr); }; });

  auto slurm = std::make_shared<SlurmOptions>();
  auto submit = std::make_shared<bool>(false);
  CLI::App* sl = app.add_subcommand(
      "slurm", "Write a Slurm job array (one shard per task) plus a dependent merge job");
  sl->add_option("CONFIG", slurm->config, "experiment YAML")->required();
  sl->add_option("-o,--script", slurm->script, "array script to write (merge script: <script>.merge)")
      ->required();
  sl->add_option("--out", slurm->out_dir, "run directory shared by the shards")->required();
  sl->add_option("--shards", slurm->shards, "array size (0 = one per task, at most 1000)")
      ->capture_default_str();
  sl->add_option("--partition", slurm->partition, "Slurm partition (default: the cluster's)");
  sl->add_option("--time", slurm->time, "wall-time limit per shard")->capture_default_str();
  sl->add_option("--cpus", slurm->cpus, "CPUs per shard (also its -j)")->capture_default_str();
  sl->add_option("--mem", slurm->mem, "memory per shard")->capture_default_str();
  sl->add_option("--handbench", slurm->handbench, "handbench binary the jobs run (default: this one)");
  sl->add_flag("--submit", *submit, "submit with sbatch after writing");
  sl->callback([=] {
    *action = [=] {
      WriteSlurmScripts(*slurm, std::cerr);
      if (*submit) std::cout << SubmitSlurmScripts(*slurm, std::cerr) << "\n";
    };
  });

  auto y_config = std::make_shared<std::string>();
  auto y_out = std::make_shared<std::string>();
  CLI::App* synth = app.add_subcommand(
      "synth", "Write an experiment's synthetic trials (rig, ground truth, detections) to HDF5");
  synth->add_option("CONFIG", *y_config, "experiment YAML")->required();
  synth->add_option("-o,--out", *y_out, "output HDF5 file")->required();
  auto render = std::make_shared<SynthRenderOptions>();
  synth->add_option("--render", render->dir, "also render every trial (PNG + video) into this directory");
  synth->add_option("--render-scale-down", render->scale_down, "render at 1/N of the image size")
      ->capture_default_str();
  synth->add_option("--render-every", render->every_nth_frame, "render every N-th frame")
      ->capture_default_str();
  synth->callback([=] { *action = [=] { SynthCommand(*y_config, *y_out, *render, std::cerr); }; });

  auto d_config = std::make_shared<std::string>();
  auto d_out = std::make_shared<std::string>();
  CLI::App* detect = app.add_subcommand(
      "detect",
      "Run an experiment's detectors once on its trials and store the detections (HDF5) for "
      "the precomputed detector (format: handbench_h5)");
  detect->add_option("CONFIG", *d_config, "experiment YAML")->required();
  detect->add_option("-o,--out", *d_out, "detections file to write (docs/hdf5_schema.md)")
      ->required();
  detect->callback([=] { *action = [=] { DetectCommand(*d_config, *d_out, std::cerr); }; });
}

void AddCalibrateCommand(CLI::App& app, Action* action) {
  auto config = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Calibrate a camera rig from ChArUco or checkerboard recordings (or corners.vnl) with "
      "mrcal; writes .cameramodel files, calibration.toml, calibration.yml and a report "
      "(docs/calibration.md)");
  cmd->add_option("CONFIG", *config, "calibration config (YAML, docs/calibration.md)")->required();
  cmd->add_option("-o,--out", *out, "output directory")->required();
  cmd->callback([=] { *action = [=] { RunCalibrate(*config, *out, std::cout); }; });
}

void AddReportCommand(CLI::App& app, Action* action) {
  auto results = std::make_shared<std::string>();
  auto o = std::make_shared<ReportOptions>();
  auto tables_only = std::make_shared<bool>(false);
  auto no_overlays = std::make_shared<bool>(false);
  auto no_video = std::make_shared<bool>(false);
  auto no_render = std::make_shared<bool>(false);
  auto no_crop = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "report", "Table II (Markdown, LaTeX, CSV), figures (PNG, SVG) and overlays from a results file");
  cmd->add_option("RESULTS", *results, "combined results file (OUT/results.h5 of handbench run)")->required();
  cmd->add_option("-o,--out", o->out_dir, "output directory (docs/reports.md)")->required();
  cmd->add_option("--factor", o->factor,
                  "compared factor: method, detector or a sweep axis path (default: compare.factor)");
  cmd->add_option("--baseline", o->baseline, "baseline level of the factor (default: the config's compare.baseline)");
  cmd->add_option("--tests", o->tests, "paired tests: paired_t, wilcoxon, bootstrap (default: compare.tests)");
  cmd->add_option("--correction", o->correction, "holm or none (default: compare.correction)");
  cmd->add_option("--metrics", o->metrics, "metric columns by task metric name (default: compare.metrics)");
  cmd->add_flag("--tables-only", *tables_only, "write only the table (Markdown, LaTeX, CSV)");
  cmd->add_option("--angles-trial", o->angles_trial, "trial of the joint-angle figure (default: the first)");
  cmd->add_option("--angles-detector", o->angles_detector, "detector of the joint-angle figure (default: the first)");
  cmd->add_option("--joints", o->joints, "joints of the joint-angle figure")->capture_default_str();
  cmd->add_flag("--no-overlays", *no_overlays, "skip the reprojection overlays");
  cmd->add_option("--overlay-trial", o->overlay_trial, "trial of the overlays (default: the first)");
  cmd->add_option("--overlay-detector", o->overlay_detector, "detector of the overlays (default: the first)");
  cmd->add_option("--overlay-method", o->overlay_method, "method of the overlays (default: the first compared one)");
  cmd->add_option("--overlay-frames", o->overlay_frames, "frames written as PNG (default: first, middle, last)");
  cmd->add_flag("--no-overlay-crop", *no_crop,
                "overlay views: whole frames, not crops around the hand");
  cmd->add_option("--overlay-scale-down", o->overlay_scale_down,
                  "whole-frame overlay view = camera image / N")
      ->capture_default_str();
  cmd->add_flag("--no-video", *no_video, "skip the overlay video");
  cmd->add_option("--video-every", o->video_every_nth_frame, "overlay video: every N-th frame")
      ->capture_default_str();
  cmd->add_flag("--no-render", *no_render, "draw overlays on blank frames instead of renders");
  cmd->add_option("--index", o->index_name, "file name of the index written in DIR")->capture_default_str();
  cmd->callback([=] {
    *action = [=] {
      ReportOptions options = *o;
      options.overlays = !*no_overlays;
      options.overlay_video = !*no_video;
      options.render = !*no_render;
      options.overlay_crop = !*no_crop;
      if (*tables_only) {
        WriteReportTables(*results, options, std::cerr);
      } else {
        WriteReport(*results, options, std::cerr);
      }
    };
  });
}

void AddCompareCommands(CLI::App& app, Action* action) {
  auto new_path = std::make_shared<std::string>();
  auto baseline_path = std::make_shared<std::string>();
  auto o = std::make_shared<CompareRunsOptions>();
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "Table II from two results files that share trial data (a new run against a published "
      "run), without rerunning the baseline");
  cmd->add_option("NEW", *new_path, "results file of the new run (results.h5 or tasks.h5)")
      ->required();
  cmd->add_option("BASELINE", *baseline_path,
                  "results file of the baseline run (results.h5 or tasks.h5)")
      ->required();
  cmd->add_option("-o,--out", o->out_dir, "output directory (docs/reports.md)")->required();
  cmd->add_option("--factor", o->factor,
                  "what the table compares: method, detector or a sweep axis path (default: "
                  "detector when the files' detector sets differ and their method sets are "
                  "equal, else method)");
  cmd->add_option("--baseline", o->baseline,
                  "baseline level of the factor (default: BASELINE's compare.baseline for the "
                  "same factor; detector: BASELINE's first detector)");
  cmd->add_option("--tests", o->tests,
                  "paired tests: paired_t, wilcoxon, bootstrap (default: BASELINE's compare.tests)")
      ->delimiter(',');
  cmd->add_option("--correction", o->correction,
                  "p-value correction: holm or none (default: BASELINE's compare.correction, "
                  "else holm)");
  cmd->add_option("--metrics", o->metrics,
                  "metric columns by task metric name (default: BASELINE's compare.metrics)")
      ->delimiter(',');
  cmd->callback([=] {
    *action = [=] { CompareRuns(*new_path, *baseline_path, *o, std::cerr); };
  });

  auto results = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  CLI::App* exp = app.add_subcommand(
      "export-tasks",
      "Write the task records of a results file (no trial arrays) to a small file that "
      "compare and report --tables-only read");
  exp->add_option("RESULTS", *results, "combined results file (OUT/results.h5)")->required();
  exp->add_option("-o,--out", *out, "file to write (e.g. tasks.h5)")->required();
  exp->callback([=] { *action = [=] { ExportTaskRecords(*results, *out, std::cerr); }; });
}

void AddExportCommand(CLI::App& app, Action* action) {
  auto results = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto o = std::make_shared<ExportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "export",
      "Write a run's reconstructions as OpenSim .trc (keypoints) and .mot (joint angles) and "
      "one tidy CSV (docs/export.md)");
  cmd->add_option("RESULTS", *results, "combined results file (OUT/results.h5)")->required();
  cmd->add_option("-o,--out", *out, "output directory")->required();
  cmd->add_option("--format", o->formats, "formats: trc, mot, csv (comma separated)")
      ->delimiter(',')
      ->check(CLI::IsMember({"trc", "mot", "csv"}))
      ->capture_default_str();
  cmd->add_option("--axes", o->axes,
                  "TRC axes: opensim = Y-up, (X,Y,Z) = (Y,Z,X) of the Z-up world; world = as "
                  "stored")
      ->check(CLI::IsMember({"opensim", "world"}))
      ->capture_default_str();
  cmd->add_option("--trc-units", o->trc_units, "TRC units: m or mm")
      ->check(CLI::IsMember({"m", "mm"}))
      ->capture_default_str();
  cmd->add_option("--trial", o->trial, "only this trial");
  cmd->add_option("--detector", o->detector, "only this detector (label)");
  cmd->add_option("--method", o->method, "only this method");
  cmd->callback([=] { *action = [=] { ExportResults(*results, *out, *o, std::cerr); }; });
}

void AddDetectorStatsCommand(CLI::App& app, Action* action) {
  auto config = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>("detector_stats_out");
  auto o = std::make_shared<DetectorStatsOptions>();
  CLI::App* cmd = app.add_subcommand(
      "detector-stats",
      "How large each detector's 2D errors are and how much its confidence tells about them "
      "(agreement with the other cameras; ground truth on synthetic data), without methods");
  cmd->add_option("CONFIG", *config, "experiment YAML")->required();
  cmd->add_option("-o,--out", *out, "output directory")->capture_default_str();
  cmd->add_option("--gross-px", o->gross_px, "gross error threshold, px")->capture_default_str();
  cmd->add_option("--gross-fraction", o->gross_fraction,
                  "gross error threshold for errors normalised by the view size")
      ->capture_default_str();
  cmd->add_option("--confident", o->confident_threshold,
                  "confidence at or above which a detection is confident")
      ->capture_default_str();
  cmd->add_option("--reference-min-confidence", o->reference_min_confidence,
                  "agreement reference: leave out other cameras' detections below this confidence")
      ->capture_default_str();
  cmd->add_flag("--reference-confidence-weights", o->reference_confidence_weights,
                "agreement reference: weight the other cameras by their confidences (default: "
                "unit weights)");
  cmd->callback([=] {
    *action = [=] { DetectorStatsCommand(*config, *out, *o, std::cout, std::cerr); };
  });
}

void AddConfidenceFitCommand(CLI::App& app, Action* action) {
  auto real = std::make_shared<std::string>();
  auto synthetic = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>("confidence_fit_out");
  auto o = std::make_shared<ConfidenceFitOptions>();
  CLI::App* cmd = app.add_subcommand(
      "confidence-fit",
      "Grid-search synthetic_error's confidence parameters so that its confidence-vs-error "
      "relation matches a real detector's (docs/synthetic.md)");
  cmd->add_option("REAL", *real, "experiment YAML with the real detections")->required();
  cmd->add_option("SYNTHETIC", *synthetic, "experiment YAML with a synthetic_error detector")
      ->required();
  cmd->add_option("-o,--out", *out, "output directory")->capture_default_str();
  cmd->add_option("--real-detector", o->real_detector, "detector of REAL (default: the first)");
  cmd->add_option("--synthetic-detector", o->synthetic_detector,
                  "detector of SYNTHETIC (default: the first)");
  cmd->add_option("--offsets", o->offsets, "confidence_offset values")->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--slopes", o->slopes, "confidence_slope values")->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--noises", o->noises, "confidence_noise values")->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--drops", o->drops, "occluded_logit_drop values")->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--gross-fraction", o->gross_fraction,
                  "gross normalised error for the reported AUROC and shares")
      ->capture_default_str();
  cmd->add_option("--errors", o->errors,
                  "errors compared: agreement or agreement_debiased (less each track's offset)")
      ->capture_default_str();
  cmd->add_option("--figure", o->figure_stem,
                  "figure path without extension (default: OUT/confidence_vs_error)");
  cmd->callback([=] {
    *action = [=] {
      const ConfidenceFitResult r = RunConfidenceFit(*real, *synthetic, *o, std::cerr);
      for (const std::string& p : WriteConfidenceFit(r, *o, *out)) std::cerr << "wrote " << p << "\n";
      const ConfidenceFitPoint& b = r.grid[r.best];
      std::cout << "fitted: confidence_offset " << b.params.offset << ", confidence_slope "
                << b.params.slope << ", confidence_noise " << b.params.noise
                << ", occluded_logit_drop " << b.params.drop << "; J = " << b.residual.total
                << " (old defaults: " << r.configured_residual.total << ")\n";
    };
  });
}

}  // namespace

int RunCli(int argc, char** argv) {
  CLI::App app{
      "handbench: reproducible benchmarks of multi-view markerless motion capture of the arm "
      "and hand",
      "handbench"};
  app.require_subcommand(1);
  Action action;
  AddVersionCommand(app, &action);
  AddListCommand(app, &action);
  AddRigCommands(app, &action);
  AddDocCommands(app, &action);
  AddModelCommands(app, &action);
  int status = 0;
  AddRunCommands(app, &action, &status);
  AddReportCommand(app, &action);
  AddCalibrateCommand(app, &action);
  AddCompareCommands(app, &action);
  AddExportCommand(app, &action);
  AddDetectorStatsCommand(app, &action);
  AddConfidenceFitCommand(app, &action);
  // CLI11 reports an unknown subcommand as "A subcommand is required": name it
  // and list the known ones instead (at any depth: `handbench rig shwo`).
  CLI::App* level = &app;
  std::string path = "handbench";
  for (int i = 1; i < argc && argv[i][0] != '-'; ++i) {
    if (level->get_require_subcommand_min() == 0) break;
    std::vector<std::string> names;
    CLI::App* next = nullptr;
    for (CLI::App* sub : level->get_subcommands([](const CLI::App*) { return true; })) {
      names.push_back(sub->get_name());
      if (sub->get_name() == argv[i]) next = sub;
    }
    if (!next) {
      std::cerr << path << ": " << UnknownNameMessage("subcommand", argv[i], names)
                << "\nRun with --help for more information.\n";
      return 2;
    }
    level = next;
    path += std::string(" ") + argv[i];
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 prints the message (or the help) and gives its own codes (106
    // for a missing required option); every usage error exits with 2
    // (docs/running.md "Exit status"), --help and --version with 0.
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (action) action();
  } catch (const Error& e) {
    std::cerr << "handbench: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    // A reader that let a library's exception out: say so, and what it was
    // given (docs/running.md "Errors").
    std::vector<std::string> args(argv + 1, argv + argc);
    std::cerr << "handbench: internal error: "
              << (dynamic_cast<const std::bad_alloc*>(&e) ? "out of memory (std::bad_alloc)"
                                                           : e.what())
              << " while running 'handbench " << Join(args, " ")
              << "' (please report it with the input files)\n";
    return 1;
  }
  return status;
}

}  // namespace hb
