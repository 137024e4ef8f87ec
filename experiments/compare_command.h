#pragma once

// Library side of `handbench compare NEW.h5 BASELINE.h5 -o DIR` and
// `handbench export-tasks RESULTS.h5 -o tasks.h5` (docs/reports.md
// "Comparing against a published run"): the comparison table (Table II, or
// along the detector or a sweep axis) from the task records of two results
// files that share trial data, e.g. a new detector's run against a published
// run, without rerunning the baseline.
//
// The two files' tasks are paired by trial id; that a trial id names the
// same data in both is proved by the trial data hash every task records
// (TaskRecord::trial_data_hash, core/trial_hash.h), not by the experiments'
// names or configs. The records are merged (union; a task present in both is
// kept once) and the table is built by BuildTable2 (results/report.h) as
// `handbench report` builds it.

#include <ostream>
#include <string>
#include <vector>

#include "results/hdf5_store.h"

namespace hb {

struct CompareRunsOptions {
  std::string out_dir;  // created if missing
  // What the table compares: "method" (methods per detector row, Table II),
  // "detector" (detectors per method row) or a sweep axis path
  // ("data.anatomy_variation"; results/report.h Table2Options::factor).
  // "" = the automatic rule (ChooseCompareFactor).
  std::string factor;
  // The baseline level of the factor; "" = the recorded compare.baseline of
  // BASELINE.h5 (else NEW.h5) when that file's compare.factor is the same
  // factor; for factor "detector" without one, BASELINE.h5's first detector
  // (its config order) that has tasks.
  std::string baseline;
  // Paired tests: paired_t, wilcoxon, bootstrap; empty = BASELINE.h5's
  // compare.tests (paired_t when it has none).
  std::vector<std::string> tests;
  // Multiple-comparison correction of the p-values: "holm" or "none";
  // "" = BASELINE.h5's compare.correction (holm when it has none).
  std::string correction;
  // Metric columns by task metric name (results/report.h MetricColumn);
  // empty = BASELINE.h5's compare.metrics (the Table II set when it has none).
  std::vector<std::string> metrics;
  // Throws hb::Error naming an empty out_dir or a correction other than
  // holm / none.
  void Check() const;
};

// One file's records and where they came from (for messages).
struct RunRecords {
  std::string name;                  // the file's base name ("baseline.h5")
  std::vector<TaskRecord> records;   // ReadTaskRecords
  std::string code_version;          // /meta code_version
};

// The records to compare and what the merge did.
struct MergedRunRecords {
  std::vector<TaskRecord> records;       // the union on the shared trials, ReadTaskRecords order
  std::vector<std::string> shared_trials;  // sorted
  std::vector<std::string> notes;        // trials left out, tasks kept once, unchecked trials
};

// Checks that the two files share trial data and merges their records:
// - every task of a file must have a trial data hash (an ok task without
//   one: the file predates trial hashes, an error saying to rerun it or to
//   rerun `handbench merge` on its run directory); the tasks of one trial id
//   must agree on it within a file and across the two files (a mismatch is
//   an error naming the trials, both hashes and what differs between the
//   tasks' configs: seed, data options, model);
// - no trial id in both files is an error naming a few of each file's;
//   trials in one file only are left out, with a note;
// - a (sweep label, detector, method, trial) in both files with the same
//   task id is one task (kept once); with different task ids it is an error
//   naming it and suggesting to rename the detector or method in the new run.
// A detector label must have the same sweep label in both files.
MergedRunRecords MergeRunRecords(const RunRecords& new_run, const RunRecords& baseline_run);

// The automatic factor: "detector" when the two files' detector sets
// differ and their method sets are equal, else "method". `reason` (nullable)
// receives a sentence stating the rule and the sets.
std::string ChooseCompareFactor(const std::vector<TaskRecord>& new_records,
                                const std::vector<TaskRecord>& baseline_records,
                                std::string* reason = nullptr);

// What `compare` wrote (paths relative to out_dir) and its notes.
struct CompareSummary {
  std::vector<std::string> files;
  std::string factor;
  std::vector<std::string> notes;
};

// `handbench compare NEW.h5 BASELINE.h5 -o DIR`: reads both files, merges
// (MergeRunRecords), builds the table along the factor (BuildTable2) and
// writes it as `handbench report` does (DIR/table2.{md,tex,csv} for the
// factor "method", else DIR/comparison_<factor>.{md,tex,csv};
// ReportTableStem), atomically, its source line naming both files. Throws hb::Error for an
// unreadable file (naming it), the merge's errors, an unknown factor,
// baseline or test (listing the known ones), or an unwritable DIR.
CompareSummary CompareRuns(const std::string& new_path, const std::string& baseline_path,
                           const CompareRunsOptions& options, std::ostream& log);

// `handbench export-tasks RESULTS.h5 -o TASKS.h5`: a records-only copy of a
// results file (/meta with its config and effective config, kind "tasks",
// and every /tasks/<id>; no /rig, no /trials), small enough to publish next
// to a report, that `compare` and `report --tables-only` read. Written
// atomically. Throws hb::Error naming an unreadable input or an unwritable
// output, or an input without task records.
void ExportTaskRecords(const std::string& results_path, const std::string& out_path,
                       std::ostream& log);

}  // namespace hb
