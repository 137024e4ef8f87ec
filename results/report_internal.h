#pragma once

// The parts of the comparison tables of results/report.h that its files
// share and that are not its interface: results/report.cc builds a table
// (BuildTable2 and its stages), results/report_notes.cc writes the notes
// under it, results/report_writers.cc formats it (Markdown, LaTeX, CSV) and
// results/report_figures.cc computes the data behind the report figures.

#include <string>
#include <vector>

#include "results/hdf5_store.h"
#include "results/report.h"

namespace hb::report_internal {

// The value of the record's metric `name`, or null when it has none.
const double* FindMetric(const TaskRecord& r, const std::string& name);

// n, mean (n >= 1) and sample sd (n >= 2) of `v`.
MethodSummary Summarize(const std::vector<double>& v);

// The row's label as the tables show it: "rtm_hand5@p1
// (detectors.0.epe_px=4)" under a sweep, else the label.
std::string RowLabel(const Table2Row& row);

// A note about one (detector row, pair, metric).
struct CellNote {
  std::string pair;      // "other vs baseline"
  std::string detector;
  std::string metric;    // column header
  std::string text;
};

// Notes with the same pair and text become one: "pair, metric A and metric B
// (det1, det2): text", appended to `notes` in the order first seen.
void AddGroupedNotes(const std::vector<CellNote>& items, std::vector<std::string>* notes);

// The task notes "observability: unobserved (held at neutral): a, b; weak:
// c (std 1.2 deg), ..." (core/data.h DeterminacySummary) summarised per
// method: how many of its tasks had each coordinate unobserved or weak, and
// the range of the weak ones' std. One note per method with such notes.
std::vector<std::string> ObservabilityNotes(const std::vector<TaskRecord>& records);

// One sentence per compared level: in how many rows it is better than the
// baseline on each metric, in how many of those significantly, and, with
// ground truth, in how many rows the pixel-derived MPJPE and the true MPJPE
// prefer the same level.
std::vector<std::string> DirectionNotes(const Table2& table, const Table2Options& options);

// Holm-adjusts every paired t and every Wilcoxon p-value of the table, one
// family per test; returns the note that says so ("" when the table has no
// p-value).
std::string HolmAdjustTable(Table2* table);

}  // namespace hb::report_internal
