#include "results/report.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <set>
#include <tuple>
#include <utility>

#include "core/error.h"
#include "results/report_internal.h"

namespace hb {

std::string GcThresholdText(const std::string& metric) {
  const bool px_name = metric.rfind("gc_", 0) == 0 && metric.size() > 5 &&
                       metric.compare(metric.size() - 2, 2, "px") == 0;
  return px_name ? metric.substr(3, metric.size() - 5) : "";
}

std::string DetectorBase(const std::string& label) { return label.substr(0, label.find('@')); }

// The GC column: GC_10 (the paper's) when the tasks have it, else the
// largest GC threshold they have (an experiment's gc_thresholds_px need not
// contain 10).
std::string ChooseGcMetric(const std::vector<TaskRecord>& records) {
  std::set<std::string> names;
  for (const TaskRecord& r : records)
    for (const auto& [name, value] : r.metrics) names.insert(name);
  if (names.count("gc_10px") || names.empty()) return "gc_10px";
  std::string best;
  double best_px = -1;
  for (const std::string& n : names) {
    const std::string number = GcThresholdText(n);
    if (number.empty()) continue;
    char* end = nullptr;
    const double px = std::strtod(number.c_str(), &end);
    if (end == number.c_str() || *end != '\0') continue;
    if (px > best_px) best_px = px, best = n;
  }
  return best.empty() ? "gc_10px" : best;
}

namespace report_internal {

const double* FindMetric(const TaskRecord& r, const std::string& name) {
  for (const auto& [n, v] : r.metrics) {
    if (n == name) return &v;
  }
  return nullptr;
}

MethodSummary Summarize(const std::vector<double>& v) {
  MethodSummary s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  const double mean = sum / v.size();
  s.mean = mean;
  if (v.size() >= 2) {
    double ss = 0;
    for (double x : v) ss += (x - mean) * (x - mean);
    s.sd = std::sqrt(ss / (v.size() - 1));
  }
  return s;
}

}  // namespace report_internal

namespace {

using report_internal::AddGroupedNotes;
using report_internal::CellNote;
using report_internal::FindMetric;
using report_internal::Summarize;

constexpr const char* kKnownTests[] = {"paired_t", "wilcoxon", "bootstrap"};

bool HasTest(const std::vector<std::string>& tests, const char* name) {
  return std::find(tests.begin(), tests.end(), name) != tests.end();
}

// Position of `name` in `order` (unlisted names after every listed one).
size_t OrderIndex(const std::vector<std::string>& order, const std::string& name) {
  const auto it = std::find(order.begin(), order.end(), name);
  return it == order.end() ? order.size() : static_cast<size_t>(it - order.begin());
}

// The first line of a message, at most 200 characters.
std::string Short(const std::string& text) {
  std::string s = text.substr(0, text.find('\n'));
  if (s.size() > 200) s = s.substr(0, 197) + "...";
  return s;
}

// Runs the configured tests on a pairing (a = other, b = baseline).
void RunTests(const Table2Options& options, MetricCell* cell) {
  const PairedSamples& p = cell->pairs;
  if (HasTest(options.tests, "paired_t")) cell->t_test = PairedTTest(p.a, p.b, options.statistics.t_test);
  if (HasTest(options.tests, "wilcoxon")) {
    cell->wilcoxon = WilcoxonSignedRank(p.a, p.b, options.statistics.wilcoxon);
  }
  if (HasTest(options.tests, "bootstrap")) {
    if (p.a.size() >= 2) {
      cell->bootstrap = BootstrapMeanDifference(p.a, p.b, options.statistics.bootstrap);
    } else {
      BootstrapResult b;
      b.status = StatStatus::kTooFewPairs;
      b.n = static_cast<int>(p.a.size());
      b.message = StrCat("BootstrapMeanDifference: n = ", b.n, ": needs at least 2 pairs");
      cell->bootstrap = b;
    }
  }
}

void FillDifferences(MetricCell* cell) {
  cell->other = Summarize(cell->pairs.a);
  cell->baseline = Summarize(cell->pairs.b);
  if (cell->other.mean && cell->baseline.mean) {
    cell->delta = *cell->other.mean - *cell->baseline.mean;
    if (*cell->baseline.mean != 0) cell->delta_percent = 100 * *cell->delta / *cell->baseline.mean;
  }
}

}  // namespace

std::vector<TaskRecord> ReadTaskRecords(const ResultFile& file) {
  std::vector<TaskRecord> records;
  for (const std::string& id : file.TaskIds()) records.push_back(file.ReadTaskRecord(id));
  std::sort(records.begin(), records.end(), [](const TaskRecord& a, const TaskRecord& b) {
    return std::tie(a.sweep_point, a.detector, a.method, a.trial_id, a.id) <
           std::tie(b.sweep_point, b.detector, b.method, b.trial_id, b.id);
  });
  return records;
}

void Table2Options::Check() const {
  for (const std::string& t : tests) {
    if (!HasTest({std::begin(kKnownTests), std::end(kKnownTests)}, t.c_str())) {
      HB_THROW(UnknownNameMessage("compare test", t, {std::begin(kKnownTests), std::end(kKnownTests)}));
    }
  }
  if (correction != "holm" && correction != "none")
    HB_THROW(UnknownNameMessage("compare correction", correction, {"holm", "none"}));
  if (factor.empty()) HB_THROW("compare factor is empty: method, detector or a sweep axis path");
  for (const std::string& m : metrics) MetricColumn(m);
  statistics.t_test.Check();
  statistics.wilcoxon.Check();
  statistics.bootstrap.Check();
}

namespace {

// A sweep label "a=1,b=x" as (path, value) pairs, in axis order; a piece
// without '=' continues the previous value (a value with a comma).
std::vector<std::pair<std::string, std::string>> SplitSweepLabel(const std::string& label) {
  std::vector<std::pair<std::string, std::string>> axes;
  if (label.empty()) return axes;
  size_t a = 0;
  while (a <= label.size()) {
    size_t b = label.find(',', a);
    if (b == std::string::npos) b = label.size();
    const std::string piece = label.substr(a, b - a);
    const size_t eq = piece.find('=');
    if (eq == std::string::npos && !axes.empty()) {
      axes.back().second += "," + piece;
    } else {
      axes.emplace_back(piece.substr(0, eq), eq == std::string::npos ? "" : piece.substr(eq + 1));
    }
    a = b + 1;
  }
  return axes;
}

// Where a record falls in a table: its level of the compared factor and its
// row (every other factor).
struct Placement {
  std::string level;
  std::string row_key;    // unique per row
  std::string row_label;  // Table2Row::label
  std::string row_sweep;  // Table2Row::sweep_label
};

class Placer {
 public:
  Placer(const std::vector<TaskRecord>& records, const Table2Options& options, const std::string& where)
      : options_(options) {
    std::set<std::string> axes;
    for (const TaskRecord& r : records)
      for (const auto& [path, value] : SplitSweepLabel(r.sweep_label)) axes.insert(path);
    if (options.factor != "method" && options.factor != "detector" && !axes.count(options.factor)) {
      std::vector<std::string> known = {"method", "detector"};
      for (const std::string& a : axes) known.push_back(a);
      HB_THROW(where, ": compare factor '", options.factor,
               "' is neither method, detector nor a sweep axis of the results. Known factors: ",
               Join(known, ", "));
    }
  }

  Placement Place(const TaskRecord& r) const {
    Placement p;
    if (options_.factor == "method") {
      p.level = r.method;
      p.row_key = p.row_label = r.detector;
      p.row_sweep = r.sweep_label;
    } else if (options_.factor == "detector") {
      p.level = DetectorBase(r.detector);
      p.row_label = r.sweep_label.empty() ? r.method : StrCat(r.method, "@p", r.sweep_point);
      p.row_key = p.row_label;
      p.row_sweep = r.sweep_label;
    } else {
      std::vector<std::string> rest;
      bool found = false;
      for (const auto& [path, value] : SplitSweepLabel(r.sweep_label)) {
        if (path == options_.factor) {
          p.level = value;
          found = true;
        } else {
          rest.push_back(path + "=" + value);
        }
      }
      if (!found) {
        HB_THROW("compare factor '", options_.factor, "': task ", r.id, " (", r.detector, ", ", r.method,
                 ", ", r.trial_id, ") has no value of it (sweep label '", r.sweep_label, "')");
      }
      p.row_sweep = Join(rest, ",");
      p.row_label = DetectorBase(r.detector) + " / " + r.method;
      p.row_key = p.row_label + "|" + p.row_sweep;
    }
    return p;
  }

 private:
  const Table2Options& options_;
};

}  // namespace

Table2Metric MetricColumn(const std::string& name) {
  if (name == "pixel_mpjpe_mm") return {name, "MPJPE (mm)", "mm"};
  if (name == "true_mpjpe_hand_mm") return {name, "true MPJPE hand (mm)", "mm"};
  const std::string gc_px = GcThresholdText(name);
  if (!gc_px.empty()) return {name, "GC q(" + gc_px + ", 0.5)", "fraction"};
  if (name.rfind("heldout_", 0) == 0 && !GcThresholdText(name.substr(8)).empty())
    return {name, "held-out GC q(" + GcThresholdText(name.substr(8)) + ", 0.5)", "fraction"};
  if (name.rfind("gc_", 0) == 0) return {name, "GC " + name, "fraction"};
  for (const char* higher : {"pck", "auc", "auroc", "detected_share"}) {
    if (name.find(higher) != std::string::npos) return {name, name, "fraction"};
  }
  auto ends = [&name](const std::string& suffix) {
    return name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  for (const auto& [suffix, unit] : std::vector<std::pair<std::string, std::string>>{
           {"_m_s2", "m/s^2"}, {"_mm", "mm"}, {"_px", "px"}, {"_deg", "deg"}, {"_pct", "%"}, {"_s", "s"}}) {
    if (ends(suffix)) return {name, name.substr(0, name.size() - suffix.size()) + " (" + unit + ")", unit};
  }
  HB_THROW("compare metric '", name,
           "': cannot tell from its name whether lower or higher is better. Understood: names ending in "
           "_mm, _px, _deg, _pct, _m_s2 or _s (an error: lower is better), gc_<d>px and heldout_gc_<d>px, "
           "and names containing pck, auc, auroc or detected_share (a fraction: higher is better)");
}

namespace {

// The words the table uses for its levels and rows.
void SetNouns(const std::string& factor, Table2* table) {
  if (factor == "method") {
    table->level_noun = "method";
    table->levels_noun = "methods";
    table->row_header = "Detector";
    table->row_noun = "detector";
  } else if (factor == "detector") {
    table->level_noun = "detector";
    table->levels_noun = "detectors";
    table->row_header = "Method";
    table->row_noun = "method";
  } else {
    table->level_noun = "value of " + factor;
    table->levels_noun = "values of " + factor;
    table->row_header = "Detector / method";
    table->row_noun = "detector / method";
  }
}

// What the file holds: where each record falls, the levels in order and the
// metrics of the ok records.
struct RecordLevels {
  std::vector<Placement> place;  // [record]
  std::set<std::string> level_set;
  std::vector<std::string> levels;  // in the table's order
  std::set<std::string> ok_metrics;
};

RecordLevels PlaceRecords(const std::vector<TaskRecord>& records, const Placer& placer,
                          const Table2Options& options) {
  RecordLevels out;
  out.place.reserve(records.size());
  std::map<std::string, int> level_point;  // sweep factor: first sweep point of each value
  for (const TaskRecord& r : records) {
    out.place.push_back(placer.Place(r));
    out.level_set.insert(out.place.back().level);
    if (!level_point.count(out.place.back().level) || r.sweep_point < level_point[out.place.back().level])
      level_point[out.place.back().level] = r.sweep_point;
    if (r.status == "ok") {
      for (const auto& m : r.metrics) out.ok_metrics.insert(m.first);
    }
  }
  out.levels.assign(out.level_set.begin(), out.level_set.end());
  std::stable_sort(out.levels.begin(), out.levels.end(), [&](const std::string& a, const std::string& b) {
    if (options.factor == "method")
      return OrderIndex(options.method_order, a) < OrderIndex(options.method_order, b);
    if (options.factor == "detector")
      return OrderIndex(options.detector_order, a) < OrderIndex(options.detector_order, b);
    return level_point[a] < level_point[b];
  });
  return out;
}

// The baseline and the compared levels (options.others, or every other level).
void SetComparedLevels(const RecordLevels& levels, const Table2Options& options,
                       const std::string& where, Table2* table) {
  if (options.baseline.empty()) {
    HB_THROW(where, ": no baseline ", table->level_noun,
             " to compare against (the experiment's compare.baseline is empty; pass one). Known: ",
             Join(levels.levels, ", "));
  }
  if (!levels.level_set.count(options.baseline)) {
    HB_THROW(where, ": compare baseline: ",
             UnknownNameMessage(table->level_noun, options.baseline, levels.levels));
  }
  table->baseline = options.baseline;
  if (options.others.empty()) {
    for (const std::string& m : levels.levels) {
      if (m != options.baseline) table->others.push_back(m);
    }
  } else {
    for (const std::string& m : options.others) {
      if (!levels.level_set.count(m))
        HB_THROW(where, ": compared ", table->level_noun, ": ",
                 UnknownNameMessage(table->level_noun, m, levels.levels));
      if (m != options.baseline) table->others.push_back(m);
    }
  }
  if (table->others.empty()) {
    HB_THROW(where, ": only the baseline '", options.baseline,
             "' is in the results: nothing to compare it with. Known ", table->levels_noun, ": ",
             Join(levels.levels, ", "));
  }
}

// The metric columns (options.metrics, or MPJPE, GC and, with ground truth,
// the true MPJPE) and whether the file has ground truth.
void SetMetricColumns(const std::vector<TaskRecord>& records, const std::set<std::string>& ok_metrics,
                      const Table2Options& options, const std::string& where, Table2* table) {
  const std::vector<std::string> ok_list(ok_metrics.begin(), ok_metrics.end());
  bool any_ok = false;
  for (const TaskRecord& r : records) any_ok = any_ok || r.status == "ok";
  if (options.metrics.empty()) {
    for (const std::string& m : {options.mpjpe_metric, options.gc_metric}) {
      if (any_ok && !ok_metrics.count(m)) {
        HB_THROW(where, ": no task has the metric '", m, "'. Metrics present: ", Join(ok_list, ", "));
      }
    }
    table->metrics.push_back({options.mpjpe_metric, "MPJPE (mm)", "mm"});
    // "gc_5px" -> "GC q(5, 0.5)"; any other name as it is.
    const std::string gc_px = GcThresholdText(options.gc_metric);
    const std::string gc_header = gc_px.empty() ? "GC " + options.gc_metric : "GC q(" + gc_px + ", 0.5)";
    table->metrics.push_back({options.gc_metric, gc_header, "fraction"});
    if (ok_metrics.count(options.true_mpjpe_metric) > 0) {
      table->metrics.push_back({options.true_mpjpe_metric, "true MPJPE hand (mm)", "mm"});
    }
  } else {
    for (const std::string& m : options.metrics) {
      if (any_ok && !ok_metrics.count(m)) {
        HB_THROW(where, ": compare metric '", m, "': no task has it. Metrics present: ", Join(ok_list, ", "));
      }
      table->metrics.push_back(MetricColumn(m));
    }
  }
  table->has_ground_truth = ok_metrics.count(options.true_mpjpe_metric) > 0;
}

// A cell's records by trial id.
using TrialTasks = std::map<std::string, const TaskRecord*>;

// The records by (row, level) and the rows in order.
struct TableCells {
  struct Row {
    std::string key, label, sweep;
  };
  std::map<std::pair<std::string, std::string>, TrialTasks> by_task;  // (row key, level)
  std::vector<Row> rows;

  const TrialTasks& Tasks(const std::string& row_key, const std::string& level) const {
    static const TrialTasks kNone;
    const auto it = by_task.find({row_key, level});
    return it == by_task.end() ? kNone : it->second;
  }
};

TableCells GroupCells(const std::vector<TaskRecord>& records, const std::vector<Placement>& place,
                      const Table2Options& options, const std::string& where, const Table2& table) {
  TableCells cells;
  struct RowInfo {
    std::string label, sweep;
    std::tuple<int, size_t, size_t, std::string> order;
  };
  std::map<std::string, RowInfo> row_info;
  for (size_t i = 0; i < records.size(); ++i) {
    const TaskRecord& r = records[i];
    const Placement& p = place[i];
    auto& cell = cells.by_task[{p.row_key, p.level}];
    if (const auto it = cell.find(r.trial_id); it != cell.end()) {
      HB_THROW(where, ": tasks ", it->second->id, " and ", r.id, " are both ", table.level_noun, " '", p.level,
               "' in row '", p.row_label, p.row_sweep.empty() ? "" : " (" + p.row_sweep + ")", "' for trial ",
               r.trial_id, ": a comparison by ", options.factor,
               " needs one task per trial in each cell (compare along another factor, or give the tasks "
               "different names)");
    }
    cell[r.trial_id] = &r;
    const size_t det_order = OrderIndex(options.detector_order, DetectorBase(r.detector));
    const size_t method_order = OrderIndex(options.method_order, r.method);
    std::tuple<int, size_t, size_t, std::string> order;
    if (options.factor == "method") order = {r.sweep_point, det_order, 0, p.row_key};
    else if (options.factor == "detector") order = {r.sweep_point, method_order, 0, p.row_key};
    else order = {0, det_order, method_order, p.row_key};
    auto [it, inserted] = row_info.emplace(p.row_key, RowInfo{p.row_label, p.row_sweep, order});
    if (!inserted && order < it->second.order) it->second.order = order;
  }
  if (options.factor != "method" && options.factor != "detector") {
    // Sweep factor: rows by the first sweep point of their other axes' values.
    std::map<std::string, int> rest_point;
    for (size_t i = 0; i < records.size(); ++i) {
      const auto it = rest_point.find(place[i].row_sweep);
      if (it == rest_point.end() || records[i].sweep_point < it->second)
        rest_point[place[i].row_sweep] = records[i].sweep_point;
    }
    for (auto& [key, info] : row_info) std::get<0>(info.order) = rest_point[info.sweep];
  }
  std::vector<std::string> keys;
  for (const auto& [key, info] : row_info) keys.push_back(key);
  std::stable_sort(keys.begin(), keys.end(), [&](const std::string& a, const std::string& b) {
    return row_info[a].order < row_info[b].order;
  });
  for (const std::string& key : keys) cells.rows.push_back({key, row_info[key].label, row_info[key].sweep});
  return cells;
}

// The notes collected while the rows are built, in the order they are
// written under the table.
struct RowNotes {
  std::vector<CellNote> pairing, small_n, absent;
  std::vector<std::string> failed;
  std::set<std::string> failed_seen;  // task ids with a failed note
};

// One metric of one (row, pair): the paired values of the ok tasks that have
// it, their summaries, differences and tests.
MetricCell BuildMetricCell(const Table2Metric& metric, const TrialTasks& base_tasks,
                           const TrialTasks& other_tasks, const std::string& other,
                           const std::string& row_label, const Table2& table,
                           const Table2Options& options, RowNotes* notes) {
  MetricCell mc;
  mc.metric = metric.name;
  std::vector<LabelledValue> a, b;
  std::vector<std::string> absent;
  for (const auto* tasks : {&other_tasks, &base_tasks}) {
    for (const auto& [trial, r] : *tasks) {
      if (r->status != "ok") continue;
      const double* v = FindMetric(*r, metric.name);
      if (v == nullptr || !std::isfinite(*v)) {
        absent.push_back((tasks == &other_tasks ? other : table.baseline) + " " + trial);
        continue;
      }
      (tasks == &other_tasks ? a : b).push_back({trial, *v});
    }
  }
  mc.pairs = PairByLabel(a, b, other, table.baseline);
  FillDifferences(&mc);
  RunTests(options, &mc);
  const CellNote w{StrCat(other, " vs ", table.baseline), row_label, metric.header, ""};
  auto note = [&w](std::string text) {
    CellNote n = w;
    n.text = std::move(text);
    return n;
  };
  if (!mc.pairs.complete()) notes->pairing.push_back(note(mc.pairs.Describe()));
  if (!absent.empty()) {
    notes->absent.push_back(note(StrCat("metric absent from ", absent.size(), " ok task(s): ",
                                        Join(absent, ", "), " (see the tasks' notes)")));
  }
  if (mc.pairs.labels.size() < 2 && !options.tests.empty()) {
    notes->small_n.push_back(note(StrCat("n = ", mc.pairs.labels.size(),
                                         " paired trial(s): no p-value (a paired test needs at least 2 pairs)")));
  }
  return mc;
}

// One (row, compared level): failed and not converged tasks, the number of
// paired trials and every metric.
PairCell BuildPairCell(const TableCells& cells, const TableCells::Row& row_keys,
                       const std::string& other, const Table2& table, const Table2Options& options,
                       RowNotes* notes) {
  PairCell cell;
  cell.baseline = table.baseline;
  cell.other = other;
  const TrialTasks& base_tasks = cells.Tasks(row_keys.key, table.baseline);
  const TrialTasks& other_tasks = cells.Tasks(row_keys.key, other);
  for (const auto* tasks : {&base_tasks, &other_tasks}) {
    for (const auto& [trial, r] : *tasks) {
      if (r->status == "ok" && !r->converged())
        (tasks == &base_tasks ? cell.not_converged_baseline : cell.not_converged_other).push_back(trial);
      if (r->status == "ok") continue;
      (tasks == &base_tasks ? cell.failed_baseline : cell.failed_other).push_back(trial);
      if (notes->failed_seen.insert(r->id).second) {
        notes->failed.push_back(StrCat("failed task ", r->id, " (", r->detector, ", ", r->method, ", ",
                                       trial, "): ", Short(r->error)));
      }
    }
  }
  for (const auto& [trial, r] : base_tasks) {
    const auto it = other_tasks.find(trial);
    if (r->status == "ok" && it != other_tasks.end() && it->second->status == "ok") ++cell.n_trials;
  }
  for (const Table2Metric& metric : table.metrics)
    cell.metrics.push_back(
        BuildMetricCell(metric, base_tasks, other_tasks, other, row_keys.label, table, options, notes));
  return cell;
}

// The Average row's cell of compared level p, metric m: the mean of the
// rows' means and of their Δ, tests on the per-trial mean over the rows for
// the trials paired in every row (`partial` receives the others).
MetricCell AverageMetricCell(const Table2& table, size_t p, size_t m, const Table2Options& options,
                             std::vector<std::string>* partial) {
  MetricCell mc;
  mc.metric = table.metrics[m].name;
  std::vector<double> base_means, other_means, deltas;
  std::map<std::string, int> seen;
  std::map<std::string, std::pair<double, double>> sums;
  for (const Table2Row& row : table.rows) {
    const MetricCell& c = row.pairs[p].metrics[m];
    if (c.baseline.mean) base_means.push_back(*c.baseline.mean);
    if (c.other.mean) other_means.push_back(*c.other.mean);
    if (c.delta) deltas.push_back(*c.delta);
    for (size_t i = 0; i < c.pairs.labels.size(); ++i) {
      ++seen[c.pairs.labels[i]];
      sums[c.pairs.labels[i]].first += c.pairs.a[i];
      sums[c.pairs.labels[i]].second += c.pairs.b[i];
    }
  }
  const int R = static_cast<int>(table.rows.size());
  std::vector<LabelledValue> a, b;
  for (const auto& [label, count] : seen) {
    if (count == R) {
      a.push_back({label, sums[label].first / R});
      b.push_back({label, sums[label].second / R});
    } else {
      partial->push_back(label);
    }
  }
  mc.pairs = PairByLabel(a, b, table.others[p], table.baseline);
  mc.baseline = Summarize(base_means);
  mc.other = Summarize(other_means);
  mc.baseline.sd.reset();
  mc.other.sd.reset();
  if (!deltas.empty()) {
    double s = 0;
    for (double d : deltas) s += d;
    mc.delta = s / deltas.size();
  }
  if (mc.baseline.mean && mc.other.mean && *mc.baseline.mean != 0) {
    mc.delta_percent = 100 * (*mc.other.mean - *mc.baseline.mean) / *mc.baseline.mean;
  }
  RunTests(options, &mc);
  return mc;
}

// The Average row: level columns as the paper's (mean of the detector
// rows); tests on the per-trial mean over the rows, for the trials paired in
// every row. Its own notes go to `avg_notes`, its small-n notes to `notes`.
Table2Row BuildAverageRow(const Table2& table, const Table2Options& options, RowNotes* notes,
                          std::vector<CellNote>* avg_notes) {
  Table2Row avg;
  avg.label = "Average";
  avg.is_average = true;
  for (size_t p = 0; p < table.others.size(); ++p) {
    PairCell cell;
    cell.baseline = table.baseline;
    cell.other = table.others[p];
    for (const Table2Row& row : table.rows) {
      const PairCell& c = row.pairs[p];
      for (const std::string& t : c.failed_baseline) cell.failed_baseline.push_back(row.label + "/" + t);
      for (const std::string& t : c.failed_other) cell.failed_other.push_back(row.label + "/" + t);
      for (const std::string& t : c.not_converged_baseline)
        cell.not_converged_baseline.push_back(row.label + "/" + t);
      for (const std::string& t : c.not_converged_other)
        cell.not_converged_other.push_back(row.label + "/" + t);
    }
    for (size_t m = 0; m < table.metrics.size(); ++m) {
      std::vector<std::string> partial;
      MetricCell mc = AverageMetricCell(table, p, m, options, &partial);
      if (m == 0) cell.n_trials = static_cast<int>(mc.pairs.labels.size());
      const std::string pair_name = StrCat(cell.other, " vs ", cell.baseline);
      if (!partial.empty()) {
        avg_notes->push_back({pair_name, "Average", table.metrics[m].header,
                              StrCat("tests use the ", mc.pairs.labels.size(),
                                     " trial(s) paired in every row; left out: ", Join(partial, ", "))});
      }
      if (mc.pairs.labels.size() < 2 && !options.tests.empty()) {
        notes->small_n.push_back(
            {pair_name, "Average", table.metrics[m].header,
             StrCat("n = ", mc.pairs.labels.size(),
                    " trial(s) paired in every row: no p-value (a paired test needs at least 2 pairs)")});
      }
      cell.metrics.push_back(std::move(mc));
    }
    avg.pairs.push_back(std::move(cell));
  }
  return avg;
}

// The notes under the table, after the Average row's: pairing, absent
// metrics, small n, failed tasks, Holm, direction, observability.
void AddTableNotes(const std::vector<TaskRecord>& records, const Table2Options& options,
                   const RowNotes& notes, Table2* table) {
  AddGroupedNotes(notes.pairing, &table->notes);
  AddGroupedNotes(notes.absent, &table->notes);
  AddGroupedNotes(notes.small_n, &table->notes);
  for (const std::string& f : notes.failed) table->notes.push_back(f);
  if (options.correction == "holm") {
    const std::string holm_note = report_internal::HolmAdjustTable(table);
    if (!holm_note.empty()) table->notes.push_back(holm_note);
  }
  for (const std::string& n : report_internal::DirectionNotes(*table, options)) table->notes.push_back(n);
  // What the methods could not determine from the keypoints (held at
  // neutral, left out of joint-angle metrics and figures) and what they
  // determined only weakly, per method over its tasks.
  for (const std::string& n : report_internal::ObservabilityNotes(records)) table->notes.push_back(n);
}

}  // namespace

Table2 BuildTable2(const std::vector<TaskRecord>& records, const Table2Options& options,
                   const std::string& source) {
  options.Check();
  const std::string where = source.empty() ? std::string("the results") : source;
  if (records.empty()) HB_THROW(where, ": no task records (/tasks is empty): nothing to report");
  const Placer placer(records, options, where);
  Table2 table;
  table.source = source;
  table.tests = options.tests;
  table.factor = options.factor;
  table.correction = options.correction;
  SetNouns(options.factor, &table);

  const RecordLevels levels = PlaceRecords(records, placer, options);
  SetComparedLevels(levels, options, where, &table);
  SetMetricColumns(records, levels.ok_metrics, options, where, &table);
  const TableCells cells = GroupCells(records, levels.place, options, where, table);

  RowNotes notes;
  for (const TableCells::Row& keys : cells.rows) {
    Table2Row row;
    row.label = keys.label;
    row.sweep_label = keys.sweep;
    for (const std::string& other : table.others)
      row.pairs.push_back(BuildPairCell(cells, keys, other, table, options, &notes));
    table.rows.push_back(std::move(row));
  }
  if (table.rows.size() >= 2) {
    std::vector<CellNote> avg_notes;
    table.rows.push_back(BuildAverageRow(table, options, &notes, &avg_notes));
    table.notes.push_back(StrCat(
        "Average row: each ", table.level_noun, " column is the mean of the ", table.rows.size() - 1, " ",
        table.row_noun, " rows", options.factor == "method" ? " (as the paper's)" : "",
        ", Δ the mean of the rows' Δ (GC: relative change of the averages); its tests pair trials on "
        "their mean over the ", table.row_noun, " rows, using the trials paired in every row."));
    AddGroupedNotes(avg_notes, &table.notes);
  }
  AddTableNotes(records, options, notes, &table);
  return table;
}

}  // namespace hb
