#include "results/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include <boost/math/distributions/students_t.hpp>

#include "core/error.h"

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

namespace {

constexpr const char* kKnownTests[] = {"paired_t", "wilcoxon", "bootstrap"};


const double* FindMetric(const TaskRecord& r, const std::string& name) {
  for (const auto& [n, v] : r.metrics) {
    if (n == name) return &v;
  }
  return nullptr;
}

bool HasTest(const std::vector<std::string>& tests, const char* name) {
  return std::find(tests.begin(), tests.end(), name) != tests.end();
}

// Position of `name` in `order` (unlisted names after every listed one).
size_t OrderIndex(const std::vector<std::string>& order, const std::string& name) {
  const auto it = std::find(order.begin(), order.end(), name);
  return it == order.end() ? order.size() : static_cast<size_t>(it - order.begin());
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

// A note about one (detector row, pair, metric).
struct CellNote {
  std::string pair;      // "other vs baseline"
  std::string detector;
  std::string metric;    // column header
  std::string text;
};

// Notes with the same pair and text become one: "pair, metric A and metric B
// (det1, det2): text".
void AddGroupedNotes(const std::vector<CellNote>& items, std::vector<std::string>* notes) {
  std::vector<std::pair<std::string, std::string>> order;
  std::map<std::pair<std::string, std::string>, std::pair<std::vector<std::string>, std::vector<std::string>>> groups;
  for (const CellNote& n : items) {
    const auto key = std::make_pair(n.pair, n.text);
    if (!groups.count(key)) order.push_back(key);
    auto& [metrics, detectors] = groups[key];
    if (std::find(metrics.begin(), metrics.end(), n.metric) == metrics.end()) metrics.push_back(n.metric);
    if (std::find(detectors.begin(), detectors.end(), n.detector) == detectors.end()) {
      detectors.push_back(n.detector);
    }
  }
  for (const auto& key : order) {
    const auto& [metrics, detectors] = groups[key];
    notes->push_back(StrCat(key.first, ", ", Join(metrics, " and "), " (", Join(detectors, ", "), "): ", key.second));
  }
}

double TQuantile(int n, double level) {
  boost::math::students_t dist(n - 1);
  return boost::math::quantile(boost::math::complement(dist, (1 - level) / 2));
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

// The task notes "observability: unobserved (held at neutral): a, b; weak:
// c (std 1.2 deg), ..." (core/data.h DeterminacySummary) summarised per
// method: how many of its tasks had each coordinate unobserved or weak, and
// the range of the weak ones' std.
std::vector<std::string> ObservabilityNotes(const std::vector<TaskRecord>& records) {
  struct Weak {
    int tasks = 0;
    double lo = INFINITY, hi = -INFINITY;
    std::string unit;
  };
  struct PerMethod {
    int tasks = 0;
    std::map<std::string, int> unobserved;
    std::map<std::string, Weak> weak;
    std::vector<std::string> order;  // first-seen order of the names
  };
  std::map<std::string, PerMethod> methods;
  auto split = [](const std::string& text, const std::string& sep) {
    std::vector<std::string> out;
    size_t a = 0;
    for (size_t b; (b = text.find(sep, a)) != std::string::npos; a = b + sep.size())
      out.push_back(text.substr(a, b - a));
    out.push_back(text.substr(a));
    return out;
  };
  for (const TaskRecord& r : records) {
    for (const std::string& n : r.notes) {
      if (n.rfind("observability: ", 0) != 0) continue;
      PerMethod& m = methods[r.method];
      ++m.tasks;
      for (const std::string& part : split(n.substr(15), "; ")) {
        const std::string held = "unobserved (held at neutral): ", weak = "weak: ";
        if (part.rfind(held, 0) == 0) {
          for (const std::string& name : split(part.substr(held.size()), ", ")) {
            if (!m.unobserved.count(name) && !m.weak.count(name)) m.order.push_back(name);
            ++m.unobserved[name];
          }
        } else if (part.rfind(weak, 0) == 0) {
          for (const std::string& entry : split(part.substr(weak.size()), "), ")) {
            const size_t open = entry.find(" (std ");
            const std::string name = entry.substr(0, open);
            if (!m.unobserved.count(name) && !m.weak.count(name)) m.order.push_back(name);
            Weak& w = m.weak[name];
            ++w.tasks;
            if (open == std::string::npos) continue;
            std::istringstream value(entry.substr(open + 6));
            double v = NAN;
            value >> v >> w.unit;
            if (!w.unit.empty() && w.unit.back() == ')') w.unit.pop_back();
            if (std::isfinite(v)) {
              w.lo = std::min(w.lo, v);
              w.hi = std::max(w.hi, v);
            }
          }
        }
      }
    }
  }
  std::vector<std::string> notes;
  for (const auto& [method, m] : methods) {
    std::vector<std::string> held, weak;
    for (const std::string& name : m.order) {
      if (m.unobserved.count(name))
        held.push_back(StrCat(name, m.unobserved.at(name) == m.tasks
                                        ? ""
                                        : StrCat(" (", m.unobserved.at(name), ")")));
      if (m.weak.count(name)) {
        const Weak& w = m.weak.at(name);
        std::string range = std::isfinite(w.lo)
                                ? ", std " + FormatFixed(w.lo, 1) +
                                      (w.hi > w.lo ? "-" + FormatFixed(w.hi, 1) : "") + " " + w.unit
                                : "";
        weak.push_back(StrCat(name, " (", w.tasks, range, ")"));
      }
    }
    std::string text =
        StrCat(method, ", observability over ", m.tasks, m.tasks == 1 ? " task" : " tasks");
    if (!held.empty())
      text +=
          "; unobserved, held at neutral and left out of joint-angle metrics: " + Join(held, ", ");
    if (!weak.empty()) text += "; weak (std > 5 deg; tasks, std): " + Join(weak, ", ");
    notes.push_back(text + " (docs/methods/observability.md)");
  }
  return notes;
}

}  // namespace

namespace {

// The p-value of a cell for the table's first p-valued test (paired_t, then
// wilcoxon, in the order configured), Holm-adjusted when the table is;
// nullopt when none is configured or the test gave none.
std::optional<double> FirstPValue(const MetricCell& c, const Table2& table) {
  const bool holm = table.correction == "holm";
  for (const std::string& t : table.tests) {
    if (t == "paired_t" && c.t_test) return holm ? c.t_test_p_holm : c.t_test->p_value;
    if (t == "wilcoxon" && c.wilcoxon) return holm ? c.wilcoxon_p_holm : c.wilcoxon->p_value;
  }
  return std::nullopt;
}

// One sentence per compared level: in how many rows it is better
// than the baseline on each metric (lower mm, higher fraction), in how many
// of those significantly (p < 0.05, the first p-valued test), and, with
// ground truth, in how many rows the pixel-derived MPJPE and the true MPJPE
// prefer the same method. So that a reader sees the direction of the
// comparison without counting cells.
std::vector<std::string> DirectionNotes(const Table2& table, const Table2Options& options) {
  std::vector<std::string> notes;
  std::string test_name;
  for (const std::string& t : table.tests)
    if (t == "paired_t" || t == "wilcoxon") {
      test_name = t == "paired_t" ? "paired t" : "Wilcoxon";
      break;
    }
  std::vector<const Table2Row*> rows;
  for (const Table2Row& row : table.rows)
    if (!row.is_average) rows.push_back(&row);
  // Does the pixel-derived MPJPE rank the methods as the true 3D error does?
  int mpjpe = -1, truth = -1;
  for (size_t m = 0; m < table.metrics.size(); ++m) {
    if (table.metrics[m].name == options.mpjpe_metric) mpjpe = static_cast<int>(m);
    if (table.metrics[m].name == options.true_mpjpe_metric) truth = static_cast<int>(m);
  }
  for (size_t p = 0; p < table.others.size(); ++p) {
    std::vector<std::string> parts;
    for (size_t m = 0; m < table.metrics.size(); ++m) {
      const bool higher_better = table.metrics[m].kind == "fraction";
      int better = 0, significant = 0, with_delta = 0;
      for (const Table2Row* row : rows) {
        const MetricCell& c = row->pairs[p].metrics[m];
        if (!c.delta) continue;
        ++with_delta;
        const bool is_better = higher_better ? *c.delta > 0 : *c.delta < 0;
        if (!is_better) continue;
        ++better;
        const std::optional<double> pv = FirstPValue(c, table);
        if (pv && *pv < 0.05) ++significant;
      }
      std::string part = StrCat(higher_better ? "higher " : "lower ", table.metrics[m].header,
                                " in ", better, " of ", with_delta);
      if (!test_name.empty()) part += StrCat(" (p < 0.05 in ", significant, ")");
      parts.push_back(part);
    }
    std::string text = StrCat("Direction, ", table.others[p], " vs ", table.baseline, " over ",
                              rows.size(), " ", table.row_noun, " row(s): ", Join(parts, "; "));
    if (!test_name.empty()) text += StrCat(" (", test_name, table.correction == "holm" ? ", Holm" : "", ")");
    if (mpjpe >= 0 && truth >= 0) {
      int agree = 0, both = 0;
      for (const Table2Row* row : rows) {
        const MetricCell& a = row->pairs[p].metrics[mpjpe];
        const MetricCell& b = row->pairs[p].metrics[truth];
        if (!a.delta || !b.delta) continue;
        ++both;
        if ((*a.delta < 0) == (*b.delta < 0)) ++agree;
      }
      text += StrCat("; the pixel-derived MPJPE and the true 3D error prefer the same ", table.level_noun, " in ",
                     agree, " of ", both, " row(s)");
    }
    notes.push_back(text + ".");
  }
  return notes;
}

// Holm-adjusts every paired t and every Wilcoxon p-value of the table, one
// family per test (rows, Average included, levels and metrics); returns the
// note that says so ("" when the table has no p-value).
std::string HolmAdjustTable(Table2* table) {
  std::vector<std::string> parts;
  for (const std::string test : {"paired_t", "wilcoxon"}) {
    std::vector<std::optional<double>*> targets;
    std::vector<double> p;
    for (Table2Row& row : table->rows)
      for (PairCell& pc : row.pairs)
        for (MetricCell& c : pc.metrics) {
          std::optional<double> value;
          if (test == "paired_t" && c.t_test && c.t_test->ok()) value = c.t_test->p_value;
          if (test == "wilcoxon" && c.wilcoxon && c.wilcoxon->ok()) value = c.wilcoxon->p_value;
          if (!value) continue;
          p.push_back(*value);
          targets.push_back(test == "paired_t" ? &c.t_test_p_holm : &c.wilcoxon_p_holm);
        }
    if (p.empty()) continue;
    const std::vector<double> adjusted = HolmAdjust(p);
    for (size_t i = 0; i < p.size(); ++i) *targets[i] = adjusted[i];
    parts.push_back(StrCat(p.size(), test == "paired_t" ? " paired t" : " Wilcoxon", " p-value(s)"));
  }
  if (parts.empty()) return "";
  return StrCat("p Holm: Holm (1979) step-down adjusted p-values; the family is every p-value of one test "
                "in this table (", Join(parts, " and "),
                ": all rows, the Average row included, compared ", table->levels_noun,
                " and metrics); the uncorrected p is beside each.");
}

}  // namespace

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
  if (options.factor == "method") {
    table.level_noun = "method";
    table.levels_noun = "methods";
    table.row_header = "Detector";
    table.row_noun = "detector";
  } else if (options.factor == "detector") {
    table.level_noun = "detector";
    table.levels_noun = "detectors";
    table.row_header = "Method";
    table.row_noun = "method";
  } else {
    table.level_noun = "value of " + options.factor;
    table.levels_noun = "values of " + options.factor;
    table.row_header = "Detector / method";
    table.row_noun = "detector / method";
  }

  // What the file holds: the levels, in order.
  std::vector<Placement> place;
  place.reserve(records.size());
  std::set<std::string> level_set;
  std::map<std::string, int> level_point;  // sweep factor: first sweep point of each value
  std::set<std::string> ok_metrics;
  for (const TaskRecord& r : records) {
    place.push_back(placer.Place(r));
    level_set.insert(place.back().level);
    if (!level_point.count(place.back().level) || r.sweep_point < level_point[place.back().level])
      level_point[place.back().level] = r.sweep_point;
    if (r.status == "ok") {
      for (const auto& m : r.metrics) ok_metrics.insert(m.first);
    }
  }
  std::vector<std::string> levels(level_set.begin(), level_set.end());
  std::stable_sort(levels.begin(), levels.end(), [&](const std::string& a, const std::string& b) {
    if (options.factor == "method")
      return OrderIndex(options.method_order, a) < OrderIndex(options.method_order, b);
    if (options.factor == "detector")
      return OrderIndex(options.detector_order, a) < OrderIndex(options.detector_order, b);
    return level_point[a] < level_point[b];
  });
  if (options.baseline.empty()) {
    HB_THROW(where, ": no baseline ", table.level_noun,
             " to compare against (the experiment's compare.baseline is empty; pass one). Known: ",
             Join(levels, ", "));
  }
  if (!level_set.count(options.baseline)) {
    HB_THROW(where, ": compare baseline: ", UnknownNameMessage(table.level_noun, options.baseline, levels));
  }
  table.baseline = options.baseline;
  if (options.others.empty()) {
    for (const std::string& m : levels) {
      if (m != options.baseline) table.others.push_back(m);
    }
  } else {
    for (const std::string& m : options.others) {
      if (!level_set.count(m))
        HB_THROW(where, ": compared ", table.level_noun, ": ", UnknownNameMessage(table.level_noun, m, levels));
      if (m != options.baseline) table.others.push_back(m);
    }
  }
  if (table.others.empty()) {
    HB_THROW(where, ": only the baseline '", options.baseline, "' is in the results: nothing to compare it with. Known ",
             table.levels_noun, ": ", Join(levels, ", "));
  }

  // Metric columns.
  const std::vector<std::string> ok_list(ok_metrics.begin(), ok_metrics.end());
  bool any_ok = false;
  for (const TaskRecord& r : records) any_ok = any_ok || r.status == "ok";
  if (options.metrics.empty()) {
    for (const std::string& m : {options.mpjpe_metric, options.gc_metric}) {
      if (any_ok && !ok_metrics.count(m)) {
        HB_THROW(where, ": no task has the metric '", m, "'. Metrics present: ", Join(ok_list, ", "));
      }
    }
    table.metrics.push_back({options.mpjpe_metric, "MPJPE (mm)", "mm"});
    // "gc_5px" -> "GC q(5, 0.5)"; any other name as it is.
    const std::string gc_px = GcThresholdText(options.gc_metric);
    const std::string gc_header = gc_px.empty() ? "GC " + options.gc_metric : "GC q(" + gc_px + ", 0.5)";
    table.metrics.push_back({options.gc_metric, gc_header, "fraction"});
    if (ok_metrics.count(options.true_mpjpe_metric) > 0) {
      table.metrics.push_back({options.true_mpjpe_metric, "true MPJPE hand (mm)", "mm"});
    }
  } else {
    for (const std::string& m : options.metrics) {
      if (any_ok && !ok_metrics.count(m)) {
        HB_THROW(where, ": compare metric '", m, "': no task has it. Metrics present: ", Join(ok_list, ", "));
      }
      table.metrics.push_back(MetricColumn(m));
    }
  }
  table.has_ground_truth = ok_metrics.count(options.true_mpjpe_metric) > 0;

  // Records by (row, level) -> trial; the rows in order.
  std::map<std::pair<std::string, std::string>, std::map<std::string, const TaskRecord*>> by_task;
  struct RowInfo {
    std::string label, sweep;
    std::tuple<int, size_t, size_t, std::string> order;
  };
  std::map<std::string, RowInfo> row_info;
  for (size_t i = 0; i < records.size(); ++i) {
    const TaskRecord& r = records[i];
    const Placement& p = place[i];
    auto& cell = by_task[{p.row_key, p.level}];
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
  std::vector<std::string> rows;
  for (const auto& [key, info] : row_info) rows.push_back(key);
  std::stable_sort(rows.begin(), rows.end(), [&](const std::string& a, const std::string& b) {
    return row_info[a].order < row_info[b].order;
  });

  std::vector<CellNote> pairing_notes, small_n_notes, absent_notes;
  std::vector<std::string> failed_notes;
  std::set<std::string> failed_seen;
  for (const std::string& key : rows) {
    Table2Row row;
    row.label = row_info[key].label;
    row.sweep_label = row_info[key].sweep;
    for (const std::string& other : table.others) {
      PairCell cell;
      cell.baseline = table.baseline;
      cell.other = other;
      const auto& base_tasks = by_task[{key, table.baseline}];
      const auto& other_tasks = by_task[{key, other}];
      for (const auto* tasks : {&base_tasks, &other_tasks}) {
        for (const auto& [trial, r] : *tasks) {
          if (r->status == "ok" && !r->converged())
            (tasks == &base_tasks ? cell.not_converged_baseline : cell.not_converged_other)
                .push_back(trial);
          if (r->status == "ok") continue;
          (tasks == &base_tasks ? cell.failed_baseline : cell.failed_other).push_back(trial);
          if (failed_seen.insert(r->id).second) {
            failed_notes.push_back(StrCat("failed task ", r->id, " (", r->detector, ", ", r->method, ", ",
                                          trial, "): ", Short(r->error)));
          }
        }
      }
      for (const auto& [trial, r] : base_tasks) {
        const auto it = other_tasks.find(trial);
        if (r->status == "ok" && it != other_tasks.end() && it->second->status == "ok") ++cell.n_trials;
      }
      const std::string pair_name = StrCat(other, " vs ", table.baseline);
      for (const Table2Metric& metric : table.metrics) {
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
        const CellNote w{pair_name, row.label, metric.header, ""};
        auto note = [&w](std::string text) {
          CellNote n = w;
          n.text = std::move(text);
          return n;
        };
        if (!mc.pairs.complete()) pairing_notes.push_back(note(mc.pairs.Describe()));
        if (!absent.empty()) {
          absent_notes.push_back(note(StrCat("metric absent from ", absent.size(), " ok task(s): ",
                                             Join(absent, ", "), " (see the tasks' notes)")));
        }
        if (mc.pairs.labels.size() < 2 && !options.tests.empty()) {
          small_n_notes.push_back(note(StrCat("n = ", mc.pairs.labels.size(),
                                              " paired trial(s): no p-value (a paired test needs at least 2 pairs)")));
        }
        cell.metrics.push_back(std::move(mc));
      }
      row.pairs.push_back(std::move(cell));
    }
    table.rows.push_back(std::move(row));
  }

  // The Average row: method columns as the paper's (mean of the detector
  // rows); tests on the per-trial mean over the rows, for the trials paired
  // in every row.
  if (table.rows.size() >= 2) {
    Table2Row avg;
    avg.label = "Average";
    avg.is_average = true;
    std::vector<CellNote> avg_notes;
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
        std::vector<std::string> partial;
        for (const auto& [label, count] : seen) {
          if (count == R) {
            a.push_back({label, sums[label].first / R});
            b.push_back({label, sums[label].second / R});
          } else {
            partial.push_back(label);
          }
        }
        mc.pairs = PairByLabel(a, b, cell.other, cell.baseline);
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
        if (m == 0) cell.n_trials = static_cast<int>(mc.pairs.labels.size());
        const std::string pair_name = StrCat(cell.other, " vs ", cell.baseline);
        if (!partial.empty()) {
          avg_notes.push_back({pair_name, "Average", table.metrics[m].header,
                               StrCat("tests use the ", mc.pairs.labels.size(),
                                      " trial(s) paired in every row; left out: ", Join(partial, ", "))});
        }
        if (mc.pairs.labels.size() < 2 && !options.tests.empty()) {
          small_n_notes.push_back(
              {pair_name, "Average", table.metrics[m].header,
               StrCat("n = ", mc.pairs.labels.size(),
                      " trial(s) paired in every row: no p-value (a paired test needs at least 2 pairs)")});
        }
        cell.metrics.push_back(std::move(mc));
      }
      avg.pairs.push_back(std::move(cell));
    }
    table.rows.push_back(std::move(avg));
    table.notes.push_back(StrCat(
        "Average row: each ", table.level_noun, " column is the mean of the ", table.rows.size() - 1, " ",
        table.row_noun, " rows", options.factor == "method" ? " (as the paper's)" : "",
        ", Δ the mean of the rows' Δ (GC: relative change of the averages); its tests pair trials on "
        "their mean over the ", table.row_noun, " rows, using the trials paired in every row."));
    AddGroupedNotes(avg_notes, &table.notes);
  }
  AddGroupedNotes(pairing_notes, &table.notes);
  AddGroupedNotes(absent_notes, &table.notes);
  AddGroupedNotes(small_n_notes, &table.notes);
  for (const std::string& f : failed_notes) table.notes.push_back(f);
  if (options.correction == "holm") {
    const std::string holm_note = HolmAdjustTable(&table);
    if (!holm_note.empty()) table.notes.push_back(holm_note);
  }
  for (const std::string& n : DirectionNotes(table, options)) table.notes.push_back(n);
  // What the methods could not determine from the keypoints (held at
  // neutral, left out of joint-angle metrics and figures) and what they
  // determined only weakly, per method over its tasks.
  for (const std::string& n : ObservabilityNotes(records)) table.notes.push_back(n);
  return table;
}

// ---------------------------------------------------------------------------
// Formatting

std::string IdentifierKey(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (std::isalnum(static_cast<unsigned char>(ch))) out += ch;
    else if (!out.empty() && out.back() != '_') out += '_';
  }
  while (!out.empty() && out.back() == '_') out.pop_back();
  return out;
}

std::string FormatFixed(double value, int decimals) {
  if (!std::isfinite(value)) return std::isnan(value) ? "nan" : (value > 0 ? "inf" : "-inf");
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  std::string s = buf;
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::string FormatPValue(double p) {
  char buf[64];
  if (p >= 0.0001) {
    std::snprintf(buf, sizeof buf, "%.4f", p);
  } else {
    std::snprintf(buf, sizeof buf, "%.1e", p);
  }
  return buf;
}

namespace {

enum class Style { kMarkdown, kLatex };

std::string Signed(const std::string& s) { return s[0] == '-' || s == FormatFixed(0, 3) ? s : "+" + s; }

std::string Dash(Style st) { return st == Style::kLatex ? "--" : "–"; }

std::string ValueCell(const MethodSummary& s, Style st) {
  if (!s.mean) return Dash(st);
  std::string out = FormatFixed(*s.mean, 3);
  if (s.sd) out += (st == Style::kLatex ? " $\\pm$ " : " ± ") + FormatFixed(*s.sd, 3);
  return out;
}

std::string DeltaCell(const MetricCell& c, const Table2Metric& m, Style st) {
  if (m.kind == "fraction") {
    if (!c.delta_percent) return Dash(st);
    std::string s = FormatFixed(*c.delta_percent, 1);
    s = (s[0] == '-' || s == "0.0") ? s : "+" + s;
    return s + (st == Style::kLatex ? "\\%" : "%");
  }
  if (!c.delta) return Dash(st);
  return Signed(FormatFixed(*c.delta, 3));
}

std::string StatusText(StatStatus s, int n) {
  switch (s) {
    case StatStatus::kTooFewPairs: return StrCat("n/a (n=", n, ")");
    case StatStatus::kZeroVariance: return "n/a (sd=0)";
    case StatStatus::kAllDifferencesZero: return "n/a (identical)";
    case StatStatus::kDegenerate: return "n/a (degenerate)";
    case StatStatus::kOk: break;
  }
  return "";
}

struct TestColumn {
  std::string test;
  std::string header;
};

std::vector<TestColumn> TestColumns(const Table2& t) {
  std::vector<TestColumn> cols;
  const bool holm = t.correction == "holm";
  for (const std::string& test : t.tests) {
    if (test == "paired_t") cols.push_back({test, "p (paired t)"});
    if (test == "paired_t" && holm) cols.push_back({"paired_t_holm", "p Holm (paired t)"});
    if (test == "wilcoxon") cols.push_back({test, "p (Wilcoxon)"});
    if (test == "wilcoxon" && holm) cols.push_back({"wilcoxon_holm", "p Holm (Wilcoxon)"});
    if (test == "bootstrap") cols.push_back({test, "95% CI of Δ (bootstrap)"});
  }
  return cols;
}

std::string TestCell(const MetricCell& c, const std::string& test, Style st) {
  if (test == "paired_t" && c.t_test) {
    if (c.t_test->ok() && c.t_test->p_value) return FormatPValue(*c.t_test->p_value);
    return StatusText(c.t_test->status, c.t_test->n);
  }
  if (test == "wilcoxon" && c.wilcoxon) {
    if (c.wilcoxon->ok() && c.wilcoxon->p_value) return FormatPValue(*c.wilcoxon->p_value);
    return StatusText(c.wilcoxon->status, c.wilcoxon->n);
  }
  if (test == "paired_t_holm" && c.t_test) {
    if (c.t_test_p_holm) return FormatPValue(*c.t_test_p_holm);
    return StatusText(c.t_test->status, c.t_test->n);
  }
  if (test == "wilcoxon_holm" && c.wilcoxon) {
    if (c.wilcoxon_p_holm) return FormatPValue(*c.wilcoxon_p_holm);
    return StatusText(c.wilcoxon->status, c.wilcoxon->n);
  }
  if (test == "bootstrap" && c.bootstrap) {
    if (c.bootstrap->ok() && c.bootstrap->ci) {
      return "[" + FormatFixed(c.bootstrap->ci->lower, 3) + ", " + FormatFixed(c.bootstrap->ci->upper, 3) + "]";
    }
    return StatusText(c.bootstrap->status, c.bootstrap->n);
  }
  return Dash(st);
}

// "0", or "3 (two_stage 1, end_to_end 2)" from the two methods' trial lists.
std::string CountCell(const PairCell& c, const std::vector<std::string>& baseline,
                      const std::vector<std::string>& other) {
  const size_t total = baseline.size() + other.size();
  if (total == 0) return "0";
  return StrCat(total, " (", c.baseline, " ", baseline.size(), ", ", c.other, " ", other.size(),
                ")");
}

std::string FailedCell(const PairCell& c) {
  return CountCell(c, c.failed_baseline, c.failed_other);
}

std::string NotConvergedCell(const PairCell& c) {
  return CountCell(c, c.not_converged_baseline, c.not_converged_other);
}

std::string LatexEscape(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    const char ch = s[i];
    if (ch == '_' || ch == '%' || ch == '&' || ch == '#' || ch == '$' || ch == '{' || ch == '}') {
      out += '\\';
      out += ch;
    } else if (s.compare(i, 2, "±") == 0) {
      out += "$\\pm$";
      i += 1;
    } else if (s.compare(i, 2, "Δ") == 0) {
      out += "$\\Delta$";
      i += 1;
    } else if (s.compare(i, 3, "–") == 0) {
      out += "--";
      i += 2;
    } else if (s.compare(i, 3, "−") == 0) {
      out += "$-$";
      i += 2;
    } else if (ch == '~') {
      out += "\\textasciitilde{}";
    } else if (ch == '^') {
      out += "\\textasciicircum{}";
    } else if (ch == '\\') {
      out += "\\textbackslash{}";
    } else {
      out += ch;
    }
  }
  return out;
}

// "rtm_hand5@p1 (detectors.0.epe_px=4)" under a sweep, else the label.
std::string RowLabel(const Table2Row& row) {
  return row.sweep_label.empty() ? row.label : row.label + " (" + row.sweep_label + ")";
}

std::string Caption(const Table2& t) {
  std::string s = t.factor == "method"
                      ? StrCat("Table II: ", Join(t.others, ", "), " against the baseline ", t.baseline, " per detector.")
                      : StrCat("Comparison of ", t.levels_noun, ": ", Join(t.others, ", "), " against the baseline ",
                               t.baseline, " per ", t.row_noun, ".");
  std::vector<std::string> described;
  for (const Table2Metric& m : t.metrics) {
    if (m.name == "pixel_mpjpe_mm") {
      described.push_back("MPJPE: the paper's pixel-derived MPJPE (G.2, median over cameras), mm");
    } else if (!GcThresholdText(m.name).empty()) {
      described.push_back(StrCat("GC: geometric consistency q(", GcThresholdText(m.name), " px, 0.5) (G.1)"));
    } else if (m.name == "true_mpjpe_hand_mm") {
      described.push_back("true MPJPE: 3D error of the 21 hand keypoints against ground truth, mm");
    } else {
      described.push_back(StrCat(m.header, ": task metric ", m.name, " (docs/metrics.md)"));
    }
  }
  s += " " + Join(described, "; ");
  s += StrCat(". Values: mean ± sd over the paired trials; Δ = other − baseline (fractions such as GC: "
              "relative change, %); n = trials where both tasks succeeded; failed = failed tasks; not conv. = succeeded tasks "
              "whose fit stopped without meeting its convergence test (included in the statistics).");
  if (!t.source.empty()) s += " Source: " + t.source + ".";
  return s;
}

}  // namespace

std::string Table2Markdown(const Table2& t) {
  const std::vector<TestColumn> tests = TestColumns(t);
  std::vector<std::string> header = {t.row_header};
  for (const std::string& other : t.others) {
    const std::string pre = t.others.size() > 1 ? other + " vs " + t.baseline + ": " : "";
    for (const Table2Metric& m : t.metrics) {
      header.push_back(pre + m.header + " " + t.baseline);
      header.push_back(pre + m.header + " " + other);
      header.push_back(pre + "Δ " + m.header.substr(0, m.header.find(" (")) +
                       (m.kind == "fraction" ? " (%)" : " (" + m.kind + ")"));
      for (const TestColumn& c : tests) header.push_back(pre + m.header.substr(0, m.header.find(" (")) + " " + c.header);
    }
    header.push_back(pre + "n");
    header.push_back(pre + "failed");
    header.push_back(pre + "not conv.");
  }
  std::ostringstream out;
  out << Caption(t) << "\n\n";
  auto line = [&out](const std::vector<std::string>& cells) {
    out << "|";
    for (const std::string& c : cells) out << " " << c << " |";
    out << "\n";
  };
  line(header);
  std::vector<std::string> sep(header.size(), "---:");
  sep[0] = ":---";
  line(sep);
  for (const Table2Row& row : t.rows) {
    std::vector<std::string> cells = {row.is_average ? std::string("**Average**") : RowLabel(row)};
    for (const PairCell& pc : row.pairs) {
      for (size_t m = 0; m < t.metrics.size(); ++m) {
        const MetricCell& c = pc.metrics[m];
        cells.push_back(ValueCell(c.baseline, Style::kMarkdown));
        cells.push_back(ValueCell(c.other, Style::kMarkdown));
        cells.push_back(DeltaCell(c, t.metrics[m], Style::kMarkdown));
        for (const TestColumn& tc : tests) cells.push_back(TestCell(c, tc.test, Style::kMarkdown));
      }
      cells.push_back(StrCat(pc.n_trials));
      cells.push_back(FailedCell(pc));
      cells.push_back(NotConvergedCell(pc));
    }
    line(cells);
  }
  if (!t.notes.empty()) {
    out << "\nNotes:\n";
    for (const std::string& n : t.notes) out << "- " << n << "\n";
  }
  return out.str();
}

std::string Table2Latex(const Table2& t) {
  const std::vector<TestColumn> tests = TestColumns(t);
  const size_t per_metric = 3 + tests.size();
  const size_t per_pair = per_metric * t.metrics.size() + 3;
  std::ostringstream out;
  out << "% Generated by handbench report; requires \\usepackage{booktabs}.\n";
  out << "\\begin{table*}[t]\n\\centering\n\\small\n";
  out << "\\caption{" << LatexEscape(Caption(t)) << "}\n";
  out << "\\label{tab:" << (t.factor == "method" ? std::string("table2") : "compare_" + IdentifierKey(t.factor)) << "}\n";
  out << "\\begin{tabular}{l";
  for (size_t p = 0; p < t.others.size(); ++p) out << std::string(per_pair, 'r');
  out << "}\n\\toprule\n";
  // Header 1: pairs (when more than one), header 2: metric groups, header 3: columns.
  if (t.others.size() > 1) {
    out << " ";
    for (const std::string& other : t.others) {
      out << " & \\multicolumn{" << per_pair << "}{c}{" << LatexEscape(other + " vs " + t.baseline) << "}";
    }
    out << " \\\\\n";
  }
  out << " ";
  size_t col = 2;
  std::string rules;
  for (size_t p = 0; p < t.others.size(); ++p) {
    for (const Table2Metric& m : t.metrics) {
      const bool lower_better = m.kind != "fraction";
      out << " & \\multicolumn{" << per_metric << "}{c}{" << (lower_better ? "$\\downarrow$ " : "$\\uparrow$ ")
          << LatexEscape(m.header) << "}";
      rules += StrCat("\\cmidrule(lr){", col, "-", col + per_metric - 1, "}");
      col += per_metric;
    }
    out << " & & & ";
    col += 3;
  }
  out << " \\\\\n" << rules << "\n";
  out << LatexEscape(t.row_header);
  for (const std::string& other : t.others) {
    for (const Table2Metric& m : t.metrics) {
      out << " & " << LatexEscape(t.baseline) << " & " << LatexEscape(other) << " & $\\Delta$"
          << (m.kind == "fraction" ? "" : " (" + LatexEscape(m.kind) + ")");
      for (const TestColumn& c : tests) out << " & " << LatexEscape(c.header);
    }
    out << " & $n$ & failed & not conv.";
  }
  out << " \\\\\n\\midrule\n";
  for (const Table2Row& row : t.rows) {
    if (row.is_average) out << "\\midrule\n";
    out << LatexEscape(RowLabel(row));
    for (const PairCell& pc : row.pairs) {
      for (size_t m = 0; m < t.metrics.size(); ++m) {
        const MetricCell& c = pc.metrics[m];
        out << " & " << ValueCell(c.baseline, Style::kLatex) << " & " << ValueCell(c.other, Style::kLatex)
            << " & " << DeltaCell(c, t.metrics[m], Style::kLatex);
        for (const TestColumn& tc : tests) out << " & " << LatexEscape(TestCell(c, tc.test, Style::kLatex));
      }
      out << " & " << pc.n_trials << " & " << LatexEscape(FailedCell(pc)) << " & "
          << LatexEscape(NotConvergedCell(pc));
    }
    out << " \\\\\n";
  }
  out << "\\bottomrule\n\\end{tabular}\n";
  if (!t.notes.empty()) {
    out << "\\par\\smallskip\\footnotesize\n\\begin{itemize}\n";
    for (const std::string& n : t.notes) out << "\\item " << LatexEscape(n) << "\n";
    out << "\\end{itemize}\n";
  }
  out << "\\end{table*}\n";
  return out.str();
}

namespace {

std::string CsvNumber(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", *v);
  return buf;
}

}  // namespace

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string Table2Csv(const Table2& t) {
  std::vector<std::string> header = {
      IdentifierKey(t.row_noun),   "sweep",           "baseline",     "other",
      "n_trials",           "failed_baseline", "failed_other", "not_converged_baseline",
      "not_converged_other"};
  for (const Table2Metric& m : t.metrics) {
    for (const char* f : {"baseline_n", "baseline_mean", "baseline_sd", "other_n", "other_mean",
                          "other_sd", "n_pairs", "delta", "delta_percent"}) {
      header.push_back(m.name + "_" + f);
    }
    for (const std::string& test : t.tests) {
      if (test == "bootstrap") {
        header.push_back(m.name + "_bootstrap_ci_lower");
        header.push_back(m.name + "_bootstrap_ci_upper");
      } else {
        header.push_back(m.name + "_p_" + test);
        if (t.correction == "holm") header.push_back(m.name + "_p_" + test + "_holm");
      }
    }
  }
  std::ostringstream out;
  out << Join(header, ",") << "\n";
  for (const Table2Row& row : t.rows) {
    for (const PairCell& pc : row.pairs) {
      std::vector<std::string> cells = {CsvField(row.label),
                                        CsvField(row.sweep_label),
                                        CsvField(pc.baseline),
                                        CsvField(pc.other),
                                        StrCat(pc.n_trials),
                                        StrCat(pc.failed_baseline.size()),
                                        StrCat(pc.failed_other.size()),
                                        StrCat(pc.not_converged_baseline.size()),
                                        StrCat(pc.not_converged_other.size())};
      for (const MetricCell& c : pc.metrics) {
        cells.push_back(StrCat(c.baseline.n));
        cells.push_back(CsvNumber(c.baseline.mean));
        cells.push_back(CsvNumber(c.baseline.sd));
        cells.push_back(StrCat(c.other.n));
        cells.push_back(CsvNumber(c.other.mean));
        cells.push_back(CsvNumber(c.other.sd));
        cells.push_back(StrCat(c.pairs.labels.size()));
        cells.push_back(CsvNumber(c.delta));
        cells.push_back(CsvNumber(c.delta_percent));
        for (const std::string& test : t.tests) {
          const bool holm = t.correction == "holm";
          if (test == "paired_t") cells.push_back(CsvNumber(c.t_test ? c.t_test->p_value : std::nullopt));
          if (test == "paired_t" && holm) cells.push_back(CsvNumber(c.t_test_p_holm));
          if (test == "wilcoxon") cells.push_back(CsvNumber(c.wilcoxon ? c.wilcoxon->p_value : std::nullopt));
          if (test == "wilcoxon" && holm) cells.push_back(CsvNumber(c.wilcoxon_p_holm));
          if (test == "bootstrap") {
            const bool ok = c.bootstrap && c.bootstrap->ci;
            cells.push_back(CsvNumber(ok ? std::optional<double>(c.bootstrap->ci->lower) : std::nullopt));
            cells.push_back(CsvNumber(ok ? std::optional<double>(c.bootstrap->ci->upper) : std::nullopt));
          }
        }
      }
      out << Join(cells, ",") << "\n";
    }
  }
  return out.str();
}

// ---------------------------------------------------------------------------
// Figure data

CurveBand MeanWithConfidenceBand(const std::vector<double>& x,
                                 const std::vector<std::vector<double>>& curves,
                                 double confidence_level) {
  if (!(confidence_level > 0 && confidence_level < 1)) {
    HB_THROW("MeanWithConfidenceBand: confidence_level = ", confidence_level, "; must be in (0, 1)");
  }
  CurveBand band;
  band.x = x;
  band.n = static_cast<int>(curves.size());
  band.confidence_level = confidence_level;
  for (size_t g = 0; g < curves.size(); ++g) {
    if (curves[g].size() != x.size()) {
      HB_THROW("MeanWithConfidenceBand: curve ", g, " has ", curves[g].size(), " points, x has ", x.size());
    }
  }
  const size_t K = x.size();
  band.mean.assign(K, NAN);
  band.lower.assign(K, NAN);
  band.upper.assign(K, NAN);
  if (curves.empty()) return band;
  const double tq = band.n >= 2 ? TQuantile(band.n, confidence_level) : NAN;
  for (size_t k = 0; k < K; ++k) {
    std::vector<double> v;
    for (const auto& c : curves) v.push_back(c[k]);
    const MethodSummary s = Summarize(v);
    band.mean[k] = *s.mean;
    if (s.sd) {
      const double half = tq * *s.sd / std::sqrt(static_cast<double>(band.n));
      band.lower[k] = *s.mean - half;
      band.upper[k] = *s.mean + half;
    }
  }
  return band;
}

std::vector<GcCurveSummary> GcCurvesAcrossSubjects(const std::vector<TaskRecord>& records,
                                                   double confidence_level) {
  // (detector, method) -> subject -> curves
  std::map<std::pair<std::string, std::string>, std::map<std::string, std::vector<const TaskRecord*>>> groups;
  std::map<std::pair<std::string, std::string>, int> failed;
  std::vector<std::pair<std::string, std::string>> order;
  for (const TaskRecord& r : records) {
    const auto key = std::make_pair(r.detector, r.method);
    if (!groups.count(key) && !failed.count(key)) order.push_back(key);
    if (r.status != "ok") {
      ++failed[key];
      groups[key];
      continue;
    }
    if (r.gc_curve.empty()) continue;
    groups[key][r.subject].push_back(&r);
  }
  std::vector<GcCurveSummary> out;
  for (const auto& key : order) {
    GcCurveSummary s;
    s.detector = key.first;
    s.method = key.second;
    s.failed = failed.count(key) ? failed[key] : 0;
    std::vector<double> x;
    std::vector<std::vector<double>> per_subject;
    for (const auto& [subject, tasks] : groups[key]) {
      std::vector<double> mean;
      for (const TaskRecord* r : tasks) {
        if (x.empty()) x = r->gc_curve_thresholds_px;
        if (r->gc_curve_thresholds_px != x || r->gc_curve.size() != x.size()) {
          HB_THROW("GC curves of ", key.first, " / ", key.second, ": task ", r->id, " (", r->trial_id,
                   ") has thresholds different from the other tasks'");
        }
        if (mean.empty()) mean.assign(x.size(), 0);
        for (size_t k = 0; k < x.size(); ++k) mean[k] += r->gc_curve[k] / tasks.size();
        ++s.trials;
        s.trial_curves.push_back(r->gc_curve);
        s.trial_ids.push_back(r->trial_id);
      }
      per_subject.push_back(mean);
      s.subjects.push_back(subject);
    }
    s.band = MeanWithConfidenceBand(x, per_subject, confidence_level);
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<SweepSeries> SweepCurves(const std::vector<TaskRecord>& records, const std::string& metric,
                                     double confidence_level) {
  // Parses the first axis of a sweep label: "a.b=2,c=3" -> ("a.b", 2).
  auto first_axis = [](const std::string& label, std::string* axis, double* value) {
    const std::string first = label.substr(0, label.find(','));
    const size_t eq = first.find('=');
    if (eq == std::string::npos) return false;
    *axis = first.substr(0, eq);
    const std::string text = first.substr(eq + 1);
    char* end = nullptr;
    *value = std::strtod(text.c_str(), &end);
    return !text.empty() && end == text.c_str() + text.size() && std::isfinite(*value);
  };
  std::map<std::pair<std::string, std::string>, std::map<double, std::vector<double>>> values;
  std::set<double> xs;
  std::string axis_name;
  std::vector<std::pair<std::string, std::string>> order;
  for (const TaskRecord& r : records) {
    std::string axis;
    double x;
    if (r.sweep_label.empty() || !first_axis(r.sweep_label, &axis, &x)) continue;
    axis_name = axis;
    xs.insert(x);
    const auto key = std::make_pair(DetectorBase(r.detector), r.method);
    if (!values.count(key)) order.push_back(key);
    auto& at = values[key][x];
    if (r.status != "ok") continue;
    const double* v = FindMetric(r, metric);
    if (v != nullptr && std::isfinite(*v)) at.push_back(*v);
  }
  std::vector<SweepSeries> out;
  for (const auto& key : order) {
    SweepSeries s;
    s.detector = key.first;
    s.method = key.second;
    s.axis = axis_name;
    s.metric = metric;
    s.band.confidence_level = confidence_level;
    s.band.n = std::numeric_limits<int>::max();
    for (double x : xs) {
      const auto& v = values[key][x];
      const CurveBand b = MeanWithConfidenceBand({x}, [&] {
        std::vector<std::vector<double>> c;
        for (double y : v) c.push_back({y});
        return c;
      }(), confidence_level);
      s.band.x.push_back(x);
      s.band.mean.push_back(b.mean[0]);
      s.band.lower.push_back(b.lower[0]);
      s.band.upper.push_back(b.upper[0]);
      s.n_per_point.push_back(static_cast<int>(v.size()));
      s.band.n = std::min(s.band.n, static_cast<int>(v.size()));
    }
    bool any = false;
    for (double m : s.band.mean) any = any || std::isfinite(m);
    if (any) out.push_back(std::move(s));
  }
  return out;
}

std::vector<PairedDifferenceGroup> TablePairedDifferences(const Table2& table, size_t metric,
                                                         double confidence_level) {
  if (metric >= table.metrics.size())
    HB_THROW("TablePairedDifferences: metric ", metric, " of a table with ", table.metrics.size(), " metrics");
  if (!(confidence_level > 0 && confidence_level < 1))
    HB_THROW("TablePairedDifferences: confidence_level = ", confidence_level, "; must be in (0, 1)");
  std::vector<PairedDifferenceGroup> groups;
  for (const Table2Row& row : table.rows) {
    if (row.is_average) continue;
    for (const PairCell& pc : row.pairs) {
      const MetricCell& c = pc.metrics.at(metric);
      PairedDifferenceGroup g;
      g.row = RowLabel(row);
      g.other = pc.other;
      g.trials = c.pairs.labels;
      for (size_t i = 0; i < c.pairs.a.size(); ++i) g.differences.push_back(c.pairs.a[i] - c.pairs.b[i]);
      const MethodSummary d = Summarize(g.differences);
      g.mean = d.mean;
      if (d.n >= 2 && d.sd) {
        const double half = TQuantile(d.n, confidence_level) * *d.sd / std::sqrt(static_cast<double>(d.n));
        g.lower = *d.mean - half;
        g.upper = *d.mean + half;
      }
      groups.push_back(std::move(g));
    }
  }
  return groups;
}

}  // namespace hb
