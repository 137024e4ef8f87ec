#include "experiments/report_commands.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <tuple>

#include "core/angles.h"
#include "core/error.h"
#include "experiments/experiment.h"
#include "experiments/report_command_internal.h"
#include "experiments/yaml_config.h"
#include "results/detector_metrics.h"
#include "results/hdf5_store.h"
#include "results/plot.h"
#include "results/report.h"

namespace hb {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> NamesOf(const ConfigNode* list) {
  std::vector<std::string> names;
  if (list == nullptr || !list->IsSequence()) return names;
  for (const ConfigNode& item : list->items()) {
    if (!item.IsMap()) continue;
    const ConfigNode* n = item.Find("name");
    if (n != nullptr && n->IsScalar()) names.push_back(n->scalar());
  }
  return names;
}

}  // namespace

RecordedConfig ReadRecordedConfig(const ResultFile& file, const RunMetadata& meta) {
  RecordedConfig c;
  if (meta.config_yaml.empty()) return c;
  c.root = ParseYamlString(meta.config_yaml, file.path() + ":/meta/config");
  if (!c.root.IsMap()) return c;
  if (const ConfigNode* cmp = c.root.Find("compare"); cmp != nullptr && cmp->IsMap()) {
    if (const ConfigNode* b = cmp->Find("baseline"); b != nullptr && b->IsScalar()) c.baseline = b->scalar();
    if (const ConfigNode* f = cmp->Find("factor"); f != nullptr && f->IsScalar()) c.factor = f->scalar();
    if (const ConfigNode* k = cmp->Find("correction"); k != nullptr && k->IsScalar()) c.correction = k->scalar();
    if (const ConfigNode* m = cmp->Find("metrics"); m != nullptr && m->IsSequence()) {
      for (const ConfigNode& item : m->items()) {
        if (item.IsScalar()) c.metrics.push_back(item.scalar());
      }
    }
    if (const ConfigNode* t = cmp->Find("tests"); t != nullptr && t->IsSequence()) {
      for (const ConfigNode& item : t->items()) {
        if (item.IsScalar()) c.tests.push_back(item.scalar());
      }
    } else {
      c.tests = CompareOptions().tests;
    }
  }
  c.methods = NamesOf(c.root.Find("methods"));
  c.detectors = NamesOf(c.root.Find("detectors"));
  if (const ConfigNode* m = c.root.Find("metrics"); m != nullptr && m->IsMap()) {
    if (const ConfigNode* l = m->Find("confidence_threshold"); l != nullptr && l->IsScalar()) {
      c.confidence_threshold = std::atof(l->scalar().c_str());
    }
  }
  return c;
}

namespace report_command {

std::string Short(const std::string& text) {
  std::string s = text.substr(0, text.find('\n'));
  if (s.size() > 200) s = s.substr(0, 197) + "...";
  return s;
}

std::string SafeName(const std::string& s) {
  std::string out = s;
  for (char& ch : out) {
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-' && ch != '.') ch = '_';
  }
  return out;
}

void MakeDir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) HB_THROW(dir, ": cannot create the output directory: ", ec.message());
}

}  // namespace report_command

namespace {

using report_command::Context;
using report_command::MakeDir;
using report_command::SafeName;
using report_command::WriteOverlays;

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) HB_THROW(path, ": cannot write");
}

// Methods in report order: for a method table the baseline, the compared
// ones, then the rest; otherwise the experiment's order, then the rest.
std::vector<std::string> MethodOrder(const std::vector<TaskRecord>& records, const Table2& table,
                                     const RecordedConfig& config) {
  std::vector<std::string> order;
  if (table.factor == "method") {
    order.push_back(table.baseline);
    for (const std::string& m : table.others) order.push_back(m);
  }
  std::vector<std::string> seen;
  for (const TaskRecord& r : records)
    if (std::find(seen.begin(), seen.end(), r.method) == seen.end()) seen.push_back(r.method);
  for (const std::string& m : config.methods)
    if (std::find(seen.begin(), seen.end(), m) != seen.end() && std::find(order.begin(), order.end(), m) == order.end())
      order.push_back(m);
  for (const std::string& m : seen)
    if (std::find(order.begin(), order.end(), m) == order.end()) order.push_back(m);
  return order;
}

// Detector labels in report order: by sweep point, then the experiment's
// detector order, then by name.
std::vector<std::string> DetectorLabels(const std::vector<TaskRecord>& records, const RecordedConfig& config) {
  std::map<std::string, int> point;
  for (const TaskRecord& r : records) point.emplace(r.detector, r.sweep_point);
  auto rank = [&config](const std::string& label) {
    const std::string base = DetectorBase(label);
    const auto it = std::find(config.detectors.begin(), config.detectors.end(), base);
    return static_cast<size_t>(it - config.detectors.begin());
  };
  std::vector<std::string> labels;
  for (const auto& [label, p] : point) labels.push_back(label);
  std::stable_sort(labels.begin(), labels.end(), [&](const std::string& a, const std::string& b) {
    return std::make_tuple(point[a], rank(a), a) < std::make_tuple(point[b], rank(b), b);
  });
  return labels;
}

Table2Options MakeTableOptions(const RecordedConfig& config, const ReportOptions& options,
                               const std::vector<TaskRecord>& records) {
  Table2Options t;
  t.gc_metric = ChooseGcMetric(records);
  t.factor = options.factor.empty() ? config.factor : options.factor;
  // The recorded baseline belongs to the recorded factor.
  t.baseline = !options.baseline.empty() ? options.baseline : t.factor == config.factor ? config.baseline : "";
  t.correction = options.correction.empty() ? config.correction : options.correction;
  t.metrics = options.metrics.empty() ? config.metrics : options.metrics;
  t.tests = options.tests.empty() ? config.tests : options.tests;
  if (options.tests.empty() && config.baseline.empty() && config.tests.empty()) t.tests = {"paired_t"};
  t.method_order = config.methods;
  t.detector_order = config.detectors;
  return t;
}

Context Load(const std::string& results_path, const ReportOptions& options) {
  Context ctx;
  ctx.path = results_path;
  ctx.file = std::make_unique<ResultFile>(ResultFile::Open(results_path));
  ctx.config = ReadRecordedConfig(*ctx.file, ctx.file->ReadMeta());
  ctx.records = ReadTaskRecords(*ctx.file);
  const Table2Options table_options = MakeTableOptions(ctx.config, options, ctx.records);
  ctx.table = BuildTable2(ctx.records, table_options, fs::path(results_path).filename().string());
  ctx.methods = MethodOrder(ctx.records, ctx.table, ctx.config);
  ctx.detectors = DetectorLabels(ctx.records, ctx.config);
  if (table_options.gc_metric != "gc_10px")
    ctx.table.notes.push_back("GC column: the tasks have no GC at 10 px (metrics.gc_thresholds_px), so it is " +
                              table_options.gc_metric + ", the largest threshold they have");
  return ctx;
}

void WriteTables(const Context& ctx, const std::string& dir, ReportSummary* summary) {
  const std::string stem = ReportTableStem(ctx.table.factor);
  WriteText(dir + "/" + stem + ".md", Table2Markdown(ctx.table));
  WriteText(dir + "/" + stem + ".tex", Table2Latex(ctx.table));
  WriteText(dir + "/" + stem + ".csv", Table2Csv(ctx.table));
  for (const char* ext : {".md", ".tex", ".csv"}) summary->files.push_back(stem + ext);
}

std::string UnitOfName(const std::string& name) {
  for (const auto& [suffix, unit] : std::vector<std::pair<std::string, std::string>>{
           {"_px", "px"}, {"_mm", "mm"}, {"_m", "m"}, {"_deg", "deg"}, {"_s", "s"}, {"_hz", "Hz"}}) {
    if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
      return " (" + unit + ")";
    }
  }
  return "";
}

// Per metric of the table: the per-trial paired differences of each row
// (x = row number, the trials spread over +-0.25 in trial order), their mean
// and 95% t CI, one panel per compared level.
void WritePairedDifferenceFigures(const Context& ctx, const std::string& dir, ReportSummary* summary) {
  const Table2& t = ctx.table;
  for (size_t m = 0; m < t.metrics.size(); ++m) {
    const std::vector<PairedDifferenceGroup> groups = TablePairedDifferences(t, m);
    Figure fig;
    fig.columns = static_cast<int>(std::min<size_t>(t.others.size(), 3));
    fig.width_px = std::max(760, 430 * fig.columns);
    fig.height_px = 470;
    fig.title = "Paired differences per trial: " + t.metrics[m].header;
    bool small_n = false;
    std::vector<std::string> row_names;
    bool any = false;
    for (size_t k = 0; k < t.others.size(); ++k) {
      Panel p;
      p.title = t.others[k] + " − " + t.baseline;
      p.x_axis.label = t.row_noun + " row (numbered in the note)";
      const std::string unit = t.metrics[m].kind == "fraction" ? "" : " (" + t.metrics[m].kind + ")";
      p.y_axis.label = "Δ " + t.metrics[m].header.substr(0, t.metrics[m].header.find(" (")) + unit;
      Series trials{"per trial", {}, {}, {}, {}, PaletteColor(0), 1, false, false};
      Series means{"mean, 95% t CI", {}, {}, {}, {}, PaletteColor(1), 2.5, false, false};
      int row = 0;
      for (const PairedDifferenceGroup& g : groups) {
        if (g.other != t.others[k]) continue;
        ++row;
        if (k == 0) row_names.push_back(StrCat(row, " = ", g.row));
        const size_t n = g.differences.size();
        for (size_t i = 0; i < n; ++i) {
          const double offset = n < 2 ? 0 : -0.25 + 0.5 * static_cast<double>(i) / static_cast<double>(n - 1);
          trials.x.insert(trials.x.end(), {row + offset, NAN});
          trials.y.insert(trials.y.end(), {g.differences[i], NAN});
          any = true;
        }
        if (g.mean) {
          means.x.insert(means.x.end(), {static_cast<double>(row), NAN});
          means.y.insert(means.y.end(), {*g.mean, NAN});
        }
        if (g.differences.size() < static_cast<size_t>(kMinGroupsForBand)) small_n = small_n || g.mean.has_value();
        if (g.lower && g.upper && g.differences.size() >= static_cast<size_t>(kMinGroupsForBand)) {
          means.x.insert(means.x.end(), {static_cast<double>(row), static_cast<double>(row), NAN});
          means.y.insert(means.y.end(), {*g.lower, *g.upper, NAN});
        }
      }
      p.x_axis.min = 0.5;
      p.x_axis.max = row + 0.5;
      p.x_axis.tick_step = 1;
      Series zero{"", {0.5, row + 0.5}, {0, 0}, {}, {}, Color{0.5, 0.5, 0.5}, 1, true, false};
      p.series = {zero, trials, means};
      p.legend = "upper right";
      fig.panels.push_back(std::move(p));
    }
    for (Panel& p : fig.panels) {
      p.note = "rows: " + Join(row_names, "; ") +
               (small_n ? StrCat("; no CI where n < ", kMinGroupsForBand, " trials") : "");
    }
    if (!any) {
      summary->notes.push_back(StrCat("paired differences of ", t.metrics[m].header, ": no paired trial: no figure"));
      continue;
    }
    const std::string stem = "figures/paired_differences_" + SafeName(t.metrics[m].name);
    WriteFigure(fig, dir + "/" + stem);
    summary->files.push_back(stem + ".png");
    summary->files.push_back(stem + ".svg");
  }
}

// Fig. 5: the GC curve per method, one figure per detector.
void WriteGcFigures(const Context& ctx, const std::string& dir, ReportSummary* summary) {
  const std::vector<GcCurveSummary> curves = GcCurvesAcrossSubjects(ctx.records);
  const std::vector<std::string>& methods = ctx.methods;
  const std::string lambda = FormatDouble(ctx.config.confidence_threshold);
  for (const std::string& det : ctx.detectors) {
    const Figure fig = GcCurveFigure(curves, det, methods, lambda);
    if (fig.panels.front().series.empty()) {
      summary->notes.push_back("GC curve of " + det + ": no task has a GC curve (all failed?): no figure");
      continue;
    }
    const std::string stem = "figures/gc_curve_" + SafeName(det);
    WriteFigure(fig, dir + "/" + stem);
    summary->files.push_back(stem + ".png");
    summary->files.push_back(stem + ".svg");
  }
}

// ---------------------------------------------------------------------------
// Detector leaderboard (docs/reports.md "Detector leaderboard"): one figure
// per reference the records have detector metrics for.
// ---------------------------------------------------------------------------
void WriteDetectorLeaderboards(const Context& ctx, const std::string& dir, ReportSummary* summary) {
  int written = 0;
  for (const DetectorReference reference :
       {DetectorReference::kGroundTruth, DetectorReference::kAgreement}) {
    const DetectorLeaderboard board = BuildDetectorLeaderboard(ctx.records, reference);
    for (const std::string& n : board.notes) summary->notes.push_back("detector leaderboard: " + n);
    if (board.entries.empty()) continue;
    ++written;
    const std::string stem =
        StrCat("figures/detector_leaderboard_", DetectorReferenceName(reference));
    WriteFigure(DetectorLeaderboardFigure(board), dir + "/" + stem);
    summary->files.push_back(stem + ".png");
    summary->files.push_back(stem + ".svg");
  }
  if (written == 0)
    summary->notes.push_back(
        "detector leaderboard: no ok task has detector metrics with PCK at 5 px (det_pck_5px or "
        "det_agree_pck_5px; metrics.detector_metrics off, pck_thresholds_px without 5, or results "
        "written before they existed): no figure");
}

// One series of the joint-angle figure: the ground truth's or a method's
// joint angles [T][Q] and their names.
struct AngleSource {
  std::string label;
  std::vector<std::string> names;
  const std::vector<double>* values;
  const Reconstruction* rec = nullptr;  // nullptr for the ground truth
};

// The panel of one joint: a line per source that has it (ground truth black
// and dashed, methods in the colours of their report order); a coordinate a
// method does not determine is left out with a note.
Panel JointAnglePanel(const std::string& joint, const std::vector<AngleSource>& sources,
                      const Trial& trial, const std::vector<std::string>& order,
                      const std::vector<double>& time, int T, ReportSummary* summary) {
  Panel p;
  p.title = joint;
  p.x_axis.label = "time (s)";
  p.y_axis.label = "angle (deg)";
  p.legend = "upper right";
  for (size_t s = 0; s < sources.size(); ++s) {
    const auto it = std::find(sources[s].names.begin(), sources[s].names.end(), joint);
    if (it == sources[s].names.end()) continue;
    const size_t q = it - sources[s].names.begin();
    const size_t Q = sources[s].names.size();
    if (sources[s].values->size() != Q * static_cast<size_t>(T)) continue;
    // A coordinate the method's keypoints do not determine is not a
    // result (held at neutral, docs/methods/observability.md); a weak one
    // is plotted with its standard deviation in the label.
    const Reconstruction* rec = sources[s].rec;
    const bool analysed = rec && rec->joint_determinacy.size() == Q;
    if (analysed && rec->joint_determinacy[q] == Determinacy::kUnobserved) {
      summary->notes.push_back("joint angles: " + sources[s].label + " does not determine " +
                               joint + " from its keypoints (held at neutral): not plotted");
      continue;
    }
    Series series;
    series.label = sources[s].label;
    if (analysed && rec->joint_determinacy[q] == Determinacy::kWeak &&
        q < rec->joint_std.size()) {
      char buf[64];
      std::snprintf(buf, sizeof(buf), " (weak: std %.1f deg)", RadToDeg(rec->joint_std[q]));
      series.label += buf;
    }
    const bool gt = s == 0 && trial.ground_truth && sources[0].label == "ground truth";
    const size_t color = std::find(order.begin(), order.end(), sources[s].label) - order.begin();
    series.color = gt ? Color{0, 0, 0} : PaletteColor(static_cast<int>(color));
    series.dashed = gt;
    series.line_width_px = gt ? 1.5 : 2;
    for (int t = 0; t < T; ++t) {
      series.x.push_back(t < static_cast<int>(time.size()) ? time[t] : t);
      series.y.push_back(RadToDeg((*sources[s].values)[t * Q + q]));
    }
    p.series.push_back(series);
  }
  return p;
}

// Fig. 4: joint angles over time, ground truth and every method that has them.
void WriteJointAngleFigure(const Context& ctx, const ReportOptions& options, const std::string& dir,
                           ReportSummary* summary) {
  const std::vector<std::string> trials = ctx.file->TrialIds();
  if (trials.empty()) {
    summary->notes.push_back("joint angles: the file has no trials: no figure");
    return;
  }
  const std::string trial_id = options.angles_trial.empty() ? trials.front() : options.angles_trial;
  if (std::find(trials.begin(), trials.end(), trial_id) == trials.end()) {
    HB_THROW(ctx.path, ": --angles-trial: ", UnknownNameMessage("trial", trial_id, trials));
  }
  const std::vector<std::string> dets = ctx.file->Detectors(trial_id);
  std::string det = options.angles_detector;
  if (det.empty() && !ctx.detectors.empty()) det = ctx.detectors.front();
  if (std::find(dets.begin(), dets.end(), det) == dets.end()) {
    if (!options.angles_detector.empty() || dets.empty()) {
      HB_THROW(ctx.path, ": --angles-detector: ", UnknownNameMessage("detector", det, dets));
    }
    det = dets.front();
  }
  const Trial trial = ctx.file->ReadTrial(trial_id);
  const Observations2D obs = ctx.file->ReadObservations(trial_id, det);
  const std::vector<double>& time = obs.timestamps_s();
  const int T = obs.num_frames();
  std::vector<AngleSource> sources;
  if (trial.ground_truth && !trial.ground_truth->joint_names.empty()) {
    sources.push_back({"ground truth", trial.ground_truth->joint_names, &trial.ground_truth->joint_angles});
  }
  std::vector<Reconstruction> recs;
  std::vector<std::string> rec_methods;
  std::vector<std::string> method_names = ctx.file->Methods(trial_id, det);
  const std::vector<std::string>& order = ctx.methods;
  std::stable_sort(method_names.begin(), method_names.end(), [&](const std::string& a, const std::string& b) {
    return std::find(order.begin(), order.end(), a) < std::find(order.begin(), order.end(), b);
  });
  std::vector<std::string> without;
  recs.reserve(method_names.size());
  for (const std::string& m : method_names) {
    recs.push_back(ctx.file->ReadReconstruction(trial_id, det, m));
    if (recs.back().joint_names.empty()) {
      without.push_back(m);
      recs.pop_back();
    } else {
      rec_methods.push_back(m);
    }
  }
  for (size_t i = 0; i < recs.size(); ++i)
    sources.push_back({rec_methods[i], recs[i].joint_names, &recs[i].joint_angles, &recs[i]});
  if (!without.empty()) {
    summary->notes.push_back("joint angles: " + Join(without, ", ") +
                             " report no joint angles (3D keypoints only): not in the joint-angle figure");
  }
  if (sources.empty()) {
    summary->notes.push_back("joint angles: trial " + trial_id +
                             " has no ground truth and no method reports joint angles: no figure");
    return;
  }
  std::set<std::string> known;
  for (const AngleSource& s : sources) known.insert(s.names.begin(), s.names.end());
  const bool explicit_joints = options.joints != ReportOptions().joints;
  std::vector<std::string> joints;
  for (const std::string& j : options.joints) {
    if (known.count(j)) {
      joints.push_back(j);
    } else if (explicit_joints) {
      HB_THROW(ctx.path, ": --joints: ", UnknownNameMessage("joint", j, {known.begin(), known.end()}));
    } else {
      summary->notes.push_back("joint angles: default joint '" + j + "' not in trial " + trial_id + ": left out");
    }
  }
  if (joints.empty()) {
    summary->notes.push_back("joint angles: none of the requested joints exist: no figure");
    return;
  }
  Figure fig;
  fig.title = "Joint angles, trial " + trial_id + ", detector " + det;
  fig.columns = joints.size() > 1 ? 2 : 1;
  const int rows = static_cast<int>((joints.size() + fig.columns - 1) / fig.columns);
  fig.width_px = fig.columns == 1 ? 800 : 1100;
  fig.height_px = 60 + 300 * rows;
  for (const std::string& joint : joints)
    fig.panels.push_back(JointAnglePanel(joint, sources, trial, ctx.methods, time, T, summary));
  const std::string stem = "figures/joint_angles_" + SafeName(trial_id) + "_" + SafeName(det);
  WriteFigure(fig, dir + "/" + stem);
  summary->files.push_back(stem + ".png");
  summary->files.push_back(stem + ".svg");
}

// Metrics against the swept value (error against detector noise).
void WriteSweepFigure(const Context& ctx, const std::string& dir, ReportSummary* summary) {
  std::vector<std::pair<std::string, std::string>> metrics = {
      {"pixel_mpjpe_mm", "pixel-derived MPJPE (mm)"}};
  const std::string gc = ChooseGcMetric(ctx.records);
  metrics.push_back({gc, "GC q(" + GcThresholdText(gc) + " px, 0.5) (fraction)"});
  if (ctx.table.has_ground_truth) metrics.push_back({"true_mpjpe_hand_mm", "true MPJPE, hand (mm)"});
  Figure fig;
  fig.columns = static_cast<int>(metrics.size());
  fig.width_px = 430 * fig.columns;
  fig.height_px = 470;
  const std::vector<std::string>& order = ctx.methods;
  std::string axis;
  for (const auto& [metric, label] : metrics) {
    std::vector<SweepSeries> series = SweepCurves(ctx.records, metric);
    if (series.empty()) continue;
    axis = series.front().axis;
    Panel p;
    p.title = label.substr(0, label.find(" ("));
    p.x_axis.label = axis + UnitOfName(axis);
    p.y_axis.label = label;
    if (metric == gc) p.y_axis.min = 0, p.y_axis.max = 1;
    p.legend = metric == gc ? "lower left" : "upper left";
    bool few = false;
    for (const SweepSeries& s : series) {
      const size_t m = std::find(order.begin(), order.end(), s.method) - order.begin();
      Series line;
      line.label = s.detector + " / " + s.method;
      line.x = s.band.x;
      line.y = s.band.mean;
      line.band_lower = s.band.lower;
      line.band_upper = s.band.upper;
      for (size_t k = 0; k < s.n_per_point.size(); ++k) {
        if (s.n_per_point[k] >= kMinGroupsForBand) continue;
        line.band_lower[k] = line.band_upper[k] = NAN;  // left out of the band
        few = true;
      }
      line.markers = true;
      line.color = PaletteColor(static_cast<int>(m));
      p.series.push_back(line);
    }
    p.note = StrCat(
        "Band: 95% CI of the mean across trials (t); ", series.front().band.n,
        " or more trial(s) per point",
        few ? StrCat("; no band where a point has fewer than ", kMinGroupsForBand, " trials") : "");
    fig.panels.push_back(p);
  }
  if (fig.panels.empty()) {
    summary->notes.push_back("no sweep in the results: no error-against-noise figure");
    return;
  }
  fig.columns = static_cast<int>(fig.panels.size());
  fig.width_px = 430 * fig.columns;
  fig.title = "Metrics against " + axis;
  WriteFigure(fig, dir + "/figures/error_vs_sweep");
  summary->files.push_back("figures/error_vs_sweep.png");
  summary->files.push_back("figures/error_vs_sweep.svg");
}

std::string Describe(const std::string& file) {
  if (file == "table2.md") return "Table II, Markdown";
  if (file == "table2.tex") return "Table II, LaTeX (booktabs)";
  if (file == "table2.csv") return "Table II, CSV (full precision, one line per row and method pair)";
  if (file.rfind("comparison_", 0) == 0) {
    const std::string ext = file.substr(file.rfind('.'));
    if (ext == ".md") return "comparison table, Markdown";
    if (ext == ".tex") return "comparison table, LaTeX (booktabs)";
    if (ext == ".csv") return "comparison table, CSV (full precision, one line per row and compared pair)";
  }
  if (file.rfind("figures/paired_differences_", 0) == 0)
    return "per-trial paired differences against the baseline with the mean and its 95% t CI";
  if (file.rfind("figures/gc_curve_", 0) == 0) return "GC curve per method with a 95% CI across subjects (Fig. 5)";
  if (file.rfind("figures/joint_angles_", 0) == 0) return "joint angles over time (Fig. 4)";
  if (file.rfind("figures/error_vs_sweep", 0) == 0) return "metrics against the swept detector setting";
  if (file.rfind("figures/detector_leaderboard_", 0) == 0)
    return "detectors ranked by PCK@5 px: PCK curve and EPE with 95% CIs across trials";
  if (file.find("overlay.avi") != std::string::npos) return "reprojection overlay video, MJPG (Fig. 3)";
  if (file.rfind("overlays/", 0) == 0) return "reprojection overlay on every camera (Fig. 3)";
  return "";
}

void WriteIndex(const Context& ctx, const std::string& dir, const std::string& name,
                const ReportSummary& summary) {
  std::string text = "# Report of " + fs::path(ctx.path).filename().string() + "\n\n";
  text += StrCat("Written by `handbench report` (docs/reports.md). Comparison of ", ctx.table.levels_noun, ": ",
                 Join(ctx.table.others, ", "), " against the baseline ", ctx.table.baseline, "; tests: ",
                 ctx.table.tests.empty() ? "none" : Join(ctx.table.tests, ", "), ".\n\n## Files\n\n");
  for (const std::string& f : summary.files) text += "- `" + f + "`: " + Describe(f) + "\n";
  text += "- `" + name + "`: this index\n";
  if (!summary.notes.empty()) {
    text += "\n## Notes\n\n";
    for (const std::string& n : summary.notes) text += "- " + n + "\n";
  }
  if (!ctx.table.notes.empty()) {
    text += "\n## Table notes\n\n";
    for (const std::string& n : ctx.table.notes) text += "- " + n + "\n";
  }
  WriteText(dir + "/" + name, text);
}

}  // namespace

std::string ReportTableStem(const std::string& factor) {
  return factor == "method" ? "table2" : "comparison_" + IdentifierKey(factor);
}

Figure GcCurveFigure(const std::vector<GcCurveSummary>& curves, const std::string& detector,
                     const std::vector<std::string>& methods, const std::string& lambda_text) {
  Panel panel;
  panel.title = "Geometric consistency, detector " + detector;
  panel.x_axis.label = "reprojection error threshold d (px)";
  panel.y_axis.label = "GC q(d, " + lambda_text + ") (fraction of detections)";
  panel.y_axis.min = 0;
  panel.y_axis.max = 1;
  panel.legend = "lower right";
  std::vector<std::string> counts, banded, per_trial;
  for (size_t m = 0; m < methods.size(); ++m) {
    for (const GcCurveSummary& c : curves) {
      if (c.detector != detector || c.method != methods[m] || c.band.x.empty()) continue;
      const bool band = c.band.n >= kMinGroupsForBand;
      const bool thin = !band && c.trials >= 2;
      Series s;
      s.label = band   ? c.method + " (mean, 95% CI)"
                : thin ? c.method + " (mean; thin: trials)"
                       : c.method;
      s.x = c.band.x;
      s.y = c.band.mean;
      if (band) s.band_lower = c.band.lower, s.band_upper = c.band.upper;
      s.color = PaletteColor(static_cast<int>(m));
      (band ? banded : per_trial).push_back(c.method);
      for (size_t k = 0; thin && k < c.trial_curves.size(); ++k) {
        Series trial;
        trial.x = c.band.x;
        trial.y = c.trial_curves[k];
        trial.color = s.color;
        trial.line_width_px = 1;
        panel.series.push_back(trial);
      }
      panel.series.push_back(s);
      counts.push_back(StrCat(c.method, ": ", c.band.n, " subject(s), ", c.trials, " trial(s)",
                              c.failed ? StrCat(", ", c.failed, " failed") : ""));
    }
  }
  std::vector<std::string> note;
  if (!banded.empty()) note.push_back("Band: 95% CI of the mean across subjects (t).");
  if (!per_trial.empty()) {
    note.push_back(StrCat(
        Join(per_trial, ", "), ": n < ", kMinGroupsForBand,
        " subjects: curves per trial, no CI (a t interval over 2 subjects spans the plot)."));
  }
  if (!counts.empty()) panel.note = Join(note, " ") + " " + Join(counts, "; ");
  Figure fig;
  fig.panels.push_back(panel);
  return fig;
}

void ReportOptions::Check() const {
  if (overlay_scale_down < 1) HB_THROW("--overlay-scale-down = ", overlay_scale_down, "; must be >= 1");
  if (video_every_nth_frame < 1) HB_THROW("--video-every = ", video_every_nth_frame, "; must be >= 1");
  for (int f : overlay_frames) {
    if (f < 0) HB_THROW("--overlay-frames: frame ", f, " is negative");
  }
  if (out_dir.empty()) HB_THROW("report: no output directory (-o DIR)");
  if (index_name.empty() || index_name.find('/') != std::string::npos) {
    HB_THROW("--index = '", index_name, "'; must be a file name without '/'");
  }
}

ReportSummary WriteReportTables(const std::string& results_path, const ReportOptions& options,
                                std::ostream& log) {
  options.Check();
  const Context ctx = Load(results_path, options);
  MakeDir(options.out_dir);
  ReportSummary summary;
  WriteTables(ctx, options.out_dir, &summary);
  log << "report: wrote " << Join(summary.files, ", ") << " to " << options.out_dir << "\n";
  return summary;
}

ReportSummary WriteReport(const std::string& results_path, const ReportOptions& options,
                          std::ostream& log) {
  options.Check();
  const Context ctx = Load(results_path, options);
  const std::string& dir = options.out_dir;
  MakeDir(dir);
  MakeDir(dir + "/figures");
  ReportSummary summary;
  WriteTables(ctx, dir, &summary);
  WritePairedDifferenceFigures(ctx, dir, &summary);
  WriteGcFigures(ctx, dir, &summary);
  WriteJointAngleFigure(ctx, options, dir, &summary);
  WriteSweepFigure(ctx, dir, &summary);
  WriteDetectorLeaderboards(ctx, dir, &summary);
  if (options.overlays) {
    WriteOverlays(ctx, options, dir, &summary, log);
  } else {
    summary.notes.push_back("overlays: off (--no-overlays)");
  }
  WriteIndex(ctx, dir, options.index_name, summary);
  summary.files.push_back(options.index_name);
  log << "report: wrote " << summary.files.size() << " files to " << dir << " (index: " << dir << "/"
      << options.index_name << ")\n";
  for (const std::string& n : summary.notes) log << "report: note: " << n << "\n";
  return summary;
}

}  // namespace hb
