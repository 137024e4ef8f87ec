#include "results/report_internal.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "core/error.h"

namespace hb::report_internal {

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

}  // namespace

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

}  // namespace hb::report_internal
