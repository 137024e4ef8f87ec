#pragma once

// What the files of `handbench report` (experiments/report_commands.h) share
// and is not its interface: experiments/report_commands.cc writes the tables,
// figures and index, experiments/report_overlays.cc the reprojection
// overlays (Fig. 3).

#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "experiments/report_commands.h"
#include "results/hdf5_store.h"
#include "results/report.h"

namespace hb::report_command {

// A results file loaded for a report: its recorded config, task records and
// the table built from them.
struct Context {
  std::string path;
  std::unique_ptr<ResultFile> file;
  RecordedConfig config;
  std::vector<TaskRecord> records;
  Table2 table;
  std::vector<std::string> methods;    // in report order (the table's, then the experiment's)
  std::vector<std::string> detectors;  // detector labels in report order
};

// The first line of a message, at most 200 characters.
std::string Short(const std::string& text);
// A file name from a label: letters, digits, '_', '-', '.'; others -> '_'.
std::string SafeName(const std::string& s);
// Creates `dir` and its parents; throws hb::Error when it cannot.
void MakeDir(const std::string& dir);

// Fig. 3: reprojection overlays of one (trial, detector, method) on every
// camera's frame (PNG frames and an MJPG video under DIR/overlays/), with
// their notes in `summary`.
void WriteOverlays(const Context& ctx, const ReportOptions& options, const std::string& dir,
                   ReportSummary* summary, std::ostream& log);

}  // namespace hb::report_command
