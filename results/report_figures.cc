#include "results/report.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <boost/math/distributions/students_t.hpp>

#include "core/error.h"
#include "results/report_internal.h"

namespace hb {

namespace {

double TQuantile(int n, double level) {
  boost::math::students_t dist(n - 1);
  return boost::math::quantile(boost::math::complement(dist, (1 - level) / 2));
}

}  // namespace

using report_internal::FindMetric;
using report_internal::RowLabel;
using report_internal::Summarize;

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
