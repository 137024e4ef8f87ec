#pragma once

// Comparison tables from a results file (docs/reports.md): the paper's
// Table II and its generalisation to any factor of the experiment, and the
// data behind the report figures (GC curve with a CI across subjects,
// metrics against a swept detector setting, per-trial paired differences).
//
// A table compares the levels of one factor against a baseline level:
//   factor "method"   (the paper's Table II): rows = detector labels (a sweep
//                     point's detectors are their own rows, "rtm_hand5@p2");
//   factor "detector": rows = methods (per sweep point, "end_to_end@p2");
//   factor = a sweep axis path ("data.anatomy_variation"): the levels are
//                     the axis' values, rows = detector / method (and the
//                     values of the other axes).
// For each compared pair (baseline, other) and each metric (by default the
// pixel-derived MPJPE, paper G.2; GC_10, G.1; the true 3D MPJPE of the hand
// points when the file has ground truth): the baseline's and the other
// level's mean +- sd over the paired trials, the difference (other -
// baseline: in the metric's unit, or the relative change in percent for
// fractions such as GC, as in the paper), the p-values of the configured
// paired tests and, with correction "holm", the Holm-adjusted p-values over
// the table's family, then the number of paired trials and of failed tasks.
//
// Pairing is by trial id within a row (every other factor held equal), on
// the intersection of the trials where both tasks succeeded and have the
// metric (PairByLabel); a difference in the trial sets is said in the notes.
// Failed tasks are counted in the table and listed in the notes, never mixed
// into the numbers. n < 2 gives no p-value and a note saying so.
//
// Determinism: the same results file and options give byte-identical
// Markdown, LaTeX and CSV (fixed formats, no locale, records sorted).

#include <optional>
#include <string>
#include <vector>

#include "results/hdf5_store.h"
#include "results/statistics.h"

namespace hb {

// Every task record of a file, sorted by (sweep point, detector, method,
// trial id, task id). Throws as ResultFile::ReadTaskRecord.
std::vector<TaskRecord> ReadTaskRecords(const ResultFile& file);

// One metric column group of the table.
struct Table2Metric {
  std::string name;      // TaskRecord metric name ("pixel_mpjpe_mm", "gc_10px", ...)
  std::string header;    // column title ("MPJPE (mm)")
  // A unit ("mm", "px", "deg", "%", "m/s^2", "s"): lower is better, values
  // and their difference in that unit (3 decimals). "fraction": higher is
  // better, values in [0, 1] (3 decimals) and the difference as the relative
  // change in % of the baseline (the paper's GC Δ).
  std::string kind = "mm";
};

// The column of a task metric by its name: "pixel_mpjpe_mm" -> "MPJPE (mm)",
// "gc_<d>px" and "heldout_gc_<d>px" -> GC q(d, 0.5) (fraction), names with
// "pck", "auc", "auroc" or "detected_share" -> fraction, otherwise the unit of the name's
// suffix (_mm, _px, _deg, _pct, _m_s2, _s; lower is better). Throws hb::Error
// for a name whose direction cannot be told from it, saying which names are
// understood.
Table2Metric MetricColumn(const std::string& name);

struct Table2Options {
  // The compared factor: "method", "detector" or a sweep axis path of the
  // results ("data.anatomy_variation", "detectors.0.epe_px").
  std::string factor = "method";
  std::string baseline;             // compared against; a level of `factor` in the file
  std::vector<std::string> others;  // empty = every other level in the file
  // Tests whose p-values are columns: "paired_t", "wilcoxon", "bootstrap"
  // (a 95% CI of the mean difference instead of a p-value).
  std::vector<std::string> tests = {"paired_t"};
  // "holm": besides each p-value, its Holm (1979) adjustment over the
  // family of that test's p-values in the table (every row, the Average row
  // included, every compared level and metric); "none".
  std::string correction = "holm";
  // Metric columns by task metric name (MetricColumn); empty = the MPJPE
  // and GC metrics below and, when any record has it, the true MPJPE.
  std::vector<std::string> metrics;
  // Method and detector order of the rows/columns (e.g. the experiment's
  // lists); names not listed follow alphabetically. Detector labels match
  // by their name before any "@p<k>".
  std::vector<std::string> method_order;
  std::vector<std::string> detector_order;
  std::string mpjpe_metric = "pixel_mpjpe_mm";
  std::string gc_metric = "gc_10px";
  // Added when any task record has it (synthetic data with ground truth).
  std::string true_mpjpe_metric = "true_mpjpe_hand_mm";
  PairedComparisonOptions statistics;  // t-test, Wilcoxon and bootstrap options
  // Throws hb::Error naming an unknown test or correction (listing the
  // known ones), an empty factor, or a metric MetricColumn refuses.
  void Check() const;
};

// One level's values of one metric on the paired trials.
struct MethodSummary {
  int n = 0;
  std::optional<double> mean;  // n >= 1
  std::optional<double> sd;    // sample sd (n - 1), n >= 2
};

// One metric of one (row, pair).
struct MetricCell {
  std::string metric;
  MethodSummary baseline;  // over pairs.labels
  MethodSummary other;
  std::optional<double> delta;          // mean(other - baseline), metric units
  std::optional<double> delta_percent;  // 100 * delta / mean(baseline)
  // a = other, b = baseline (so mean differences are other - baseline).
  PairedSamples pairs;
  std::optional<PairedTTestResult> t_test;  // present when the test is configured
  std::optional<WilcoxonResult> wilcoxon;
  std::optional<BootstrapResult> bootstrap;
  // Holm-adjusted p-values (Table2Options::correction "holm"), present when
  // the test gave a p-value.
  std::optional<double> t_test_p_holm;
  std::optional<double> wilcoxon_p_holm;
};

// One (row, method pair).
struct PairCell {
  std::string baseline;
  std::string other;
  std::vector<std::string> failed_baseline;  // trial ids of the baseline's failed tasks
  std::vector<std::string> failed_other;
  // Trial ids of ok tasks whose method had a solve that stopped without
  // meeting its convergence test (TaskRecord::converged() false); they are in
  // the statistics.
  std::vector<std::string> not_converged_baseline;
  std::vector<std::string> not_converged_other;
  int n_trials = 0;  // trials where both tasks are ok (the pairing before metric availability)
  std::vector<MetricCell> metrics;  // in Table2::metrics order
};

struct Table2Row {
  // Factor method: the detector label; detector: the method (with "@p<k>"
  // under a sweep); a sweep axis: "detector / method". "Average" for the
  // Average row.
  std::string label;
  // The sweep point of the row ("detectors.0.epe_px=2"; for a sweep factor
  // the other axes' values), "" without a sweep.
  std::string sweep_label;
  bool is_average = false;
  std::vector<PairCell> pairs;  // in Table2::others order
};

struct Table2 {
  std::string source;  // the results file
  std::string factor = "method";     // Table2Options::factor
  std::string level_noun = "method"; // "method", "detector", or "value of <axis>"
  std::string levels_noun = "methods"; // its plural: "methods", "detectors", "values of <axis>"
  std::string row_header = "Detector";  // first column: "Detector", "Method" or "Detector / method"
  std::string row_noun = "detector";    // "detector", "method" or "detector / method"
  std::string correction = "holm";
  std::string baseline;
  std::vector<std::string> others;
  std::vector<std::string> tests;
  std::vector<Table2Metric> metrics;
  bool has_ground_truth = false;
  std::vector<Table2Row> rows;  // rows, then "Average" (when more than one row)
  // Plain sentences: failed tasks, pairings on an intersection, n < 2,
  // metrics absent from some tasks, how the Average row is formed.
  std::vector<std::string> notes;
};

// Builds the table from task records (ReadTaskRecords). Throws hb::Error when
// the factor is neither method, detector nor a sweep axis of the records
// (listing the axes), when the baseline or another named level is not in
// the records (listing the known levels), when there is no other level to
// compare, when no record has a metric of the table (listing the metrics
// present), when two tasks fall in the same cell for the same trial, or as
// Table2Options::Check.
Table2 BuildTable2(const std::vector<TaskRecord>& records, const Table2Options& options,
                   const std::string& source = "");

// The detector's name of a record's detector label: the label without its
// sweep point ("rtm_hand5@p2" -> "rtm_hand5"; "rtm_hand5" as it is).
std::string DetectorBase(const std::string& label);

// The threshold part of a geometric-consistency metric name as the runner
// writes it ("gc_10px" -> "10", "gc_2.5px" -> "2.5"); "" for a name that is
// not "gc_<d>px".
std::string GcThresholdText(const std::string& metric);

// The metric of the Table II GC column: "gc_10px" (the paper's GC_10) when
// any record has it or no record has a GC metric, else the records' largest
// gc_<d>px (an experiment's metrics.gc_thresholds_px need not contain 10).
std::string ChooseGcMetric(const std::vector<TaskRecord>& records);

// Writers. Markdown: a pipe table with a caption line and the notes as a
// list. LaTeX: a booktabs table (\toprule, \cmidrule, \midrule, \bottomrule)
// in a table environment with the notes under it. CSV: one line per (row,
// pair) with every number at full precision (%.9g) and empty fields where a
// value is undefined.
std::string Table2Markdown(const Table2& table);
std::string Table2Latex(const Table2& table);
std::string Table2Csv(const Table2& table);

// One CSV field as RFC 4180 writes it: as is, or in double quotes (inner
// quotes doubled) when it holds a comma, a quote or a line break.
std::string CsvField(const std::string& s);

// `s` as letters, digits and '_': every run of other characters one '_',
// none at the ends ("detector / method" -> "detector_method",
// "data.anatomy_variation" -> "data_anatomy_variation"); for CSV column
// names, LaTeX labels and file names.
std::string IdentifierKey(const std::string& s);

// Fixed-point text with `decimals` digits and no "-0" (deterministic, C locale).
std::string FormatFixed(double value, int decimals);
// A p-value: "0.0123" (4 decimals) down to 0.0001, else "3.2e-05".
std::string FormatPValue(double p);

// ---------------------------------------------------------------------------
// Figure data

// The per-trial paired differences (other - baseline, in the metric's unit;
// for fractions the absolute difference, not the relative one) of one
// metric in one (row, compared level) cell of a table, and their mean with
// a two-sided t confidence interval (mean +- t_{(1+level)/2, n-1} sd /
// sqrt(n); none with n < 2).
struct PairedDifferenceGroup {
  std::string row;    // row label with its sweep label, as the table shows it
  std::string other;  // the compared level
  std::vector<std::string> trials;
  std::vector<double> differences;
  std::optional<double> mean;
  std::optional<double> lower;
  std::optional<double> upper;
};
// Every non-Average row x compared level of `table` for its metric number
// `metric` (index into table.metrics), rows in table order, levels in
// table.others order. Throws hb::Error for an index out of range or a
// level outside (0, 1).
std::vector<PairedDifferenceGroup> TablePairedDifferences(const Table2& table, size_t metric,
                                                         double confidence_level = 0.95);
// ---------------------------------------------------------------------------

// A mean curve over groups with a two-sided t confidence interval:
// mean_k +- t_{(1+level)/2, n-1} sd_k / sqrt(n) over the n groups at every
// point k. lower/upper are NaN with n < 2 (no interval).
struct CurveBand {
  std::vector<double> x;
  std::vector<double> mean;
  std::vector<double> lower;
  std::vector<double> upper;
  int n = 0;
  double confidence_level = 0.95;
};
// `curves` [n groups][K] on the common abscissa `x` (size K). Throws
// hb::Error on size mismatches or a level outside (0, 1).
CurveBand MeanWithConfidenceBand(const std::vector<double>& x,
                                 const std::vector<std::vector<double>>& curves,
                                 double confidence_level = 0.95);

// The GC curve of one method on one detector, averaged per subject (mean of
// the subject's trials), then across subjects with a CI (paper Fig. 5).
struct GcCurveSummary {
  std::string detector;
  std::string method;
  CurveBand band;                 // x = thresholds, px; values = q(d, lambda) in [0, 1]
  std::vector<std::string> subjects;
  int trials = 0;                 // ok tasks with a curve
  int failed = 0;                 // failed tasks (not in the curve)
  // The ok tasks' own curves (x = band.x), by subject then record order, and
  // their trial ids: what a figure draws when band.n < kMinGroupsForBand.
  std::vector<std::vector<double>> trial_curves;
  std::vector<std::string> trial_ids;
};
// The fewest groups (subjects, trials) for which a report figure draws a t
// confidence band. With n = 2 the 95% t quantile is 12.7 (1 degree of
// freedom): the band spans the whole plot and says nothing; below this the
// figures draw the individual curves or points instead and say so.
constexpr int kMinGroupsForBand = 3;
// For every (detector, method) of the records with curves. Tasks whose
// curve thresholds differ from the first one's are an hb::Error naming them.
std::vector<GcCurveSummary> GcCurvesAcrossSubjects(const std::vector<TaskRecord>& records,
                                                   double confidence_level = 0.95);

// A metric against the swept value: one series per (detector name, method),
// x = the value of the first sweep axis ("detectors.0.epe_px=2" -> 2), mean
// over ok trials and a CI across trials.
struct SweepSeries {
  std::string detector;  // detector name without "@p<k>"
  std::string method;
  std::string axis;      // "detectors.0.epe_px"
  std::string metric;
  CurveBand band;
  std::vector<int> n_per_point;  // trials per x
};
// Empty when the records have no sweep (or no numeric first axis). Points
// where a method has no value are NaN in mean and band.
std::vector<SweepSeries> SweepCurves(const std::vector<TaskRecord>& records,
                                     const std::string& metric, double confidence_level = 0.95);

}  // namespace hb
