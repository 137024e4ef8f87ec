#include "experiments/compare_command.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "core/error.h"
#include "core/text_file.h"
#include "experiments/report_commands.h"
#include "experiments/runner.h"
#include "experiments/experiment.h"
#include "results/report.h"

namespace hb {

namespace fs = std::filesystem;

namespace {

// At most `n` items, then "and k more".
std::string FirstFew(const std::vector<std::string>& items, size_t n = 5) {
  std::vector<std::string> head(items.begin(), items.begin() + std::min(n, items.size()));
  std::string s = Join(head, ", ");
  if (items.size() > n) s += StrCat(" and ", items.size() - n, " more");
  return s;
}

std::string SetText(const std::set<std::string>& s) {
  return "{" + Join(std::vector<std::string>(s.begin(), s.end()), ", ") + "}";
}

// The trial-data part of a task's effective config (TaskSpec::
// trial_data_config: everything before its `detector:` key) as
// "path: value" entries, without the experiment's name (which the task ids
// include but the data does not depend on). Nested keys are joined with '.'
// and list items with ", ".
std::map<std::string, std::string> TrialDataEntries(const std::string& config_yaml) {
  std::map<std::string, std::string> out;
  std::vector<std::pair<int, std::string>> stack;  // (indent, key)
  size_t pos = 0;
  while (pos < config_yaml.size()) {
    size_t end = config_yaml.find('\n', pos);
    if (end == std::string::npos) end = config_yaml.size();
    const std::string line = config_yaml.substr(pos, end - pos);
    pos = end + 1;
    const size_t indent = line.find_first_not_of(' ');
    if (indent == std::string::npos) continue;
    if (indent == 0 && (line.rfind("detector:", 0) == 0 || line.rfind("method:", 0) == 0)) break;
    std::string body = line.substr(indent);
    while (!stack.empty() && stack.back().first >= static_cast<int>(indent)) stack.pop_back();
    std::string prefix;
    for (const auto& [i, k] : stack) prefix += k + ".";
    if (body.rfind("- ", 0) == 0) {
      std::string key = prefix.empty() ? std::string("-") : prefix.substr(0, prefix.size() - 1);
      std::string& v = out[key];
      v += (v.empty() ? "" : ", ") + body.substr(2);
      continue;
    }
    const size_t colon = body.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = body.substr(0, colon);
    std::string value = colon + 1 < body.size() ? body.substr(colon + 1) : "";
    if (!value.empty() && value[0] == ' ') value = value.substr(1);
    if (value.empty()) {
      stack.emplace_back(static_cast<int>(indent), key);
      continue;
    }
    if (stack.empty() && key == "experiment") continue;
    out[prefix + key] = value;
  }
  return out;
}

// What differs between two tasks' trial-data configs, e.g. "seed: 12 in
// new.h5, 11 in baseline.h5; data.duration_s: 2 in new.h5, 1 in
// baseline.h5"; "" when they agree.
std::string ConfigDifference(const TaskRecord& a, const std::string& a_name, const TaskRecord& b,
                             const std::string& b_name) {
  const auto ea = TrialDataEntries(a.config_yaml);
  const auto eb = TrialDataEntries(b.config_yaml);
  std::set<std::string> keys;
  for (const auto& [k, v] : ea) keys.insert(k);
  for (const auto& [k, v] : eb) keys.insert(k);
  std::vector<std::string> parts;
  for (const std::string& k : keys) {
    const auto ia = ea.find(k);
    const auto ib = eb.find(k);
    const std::string va = ia == ea.end() ? "(absent)" : ia->second;
    const std::string vb = ib == eb.end() ? "(absent)" : ib->second;
    if (va != vb) parts.push_back(StrCat(k, ": ", va, " in ", a_name, ", ", vb, " in ", b_name));
  }
  return Join(parts, "; ");
}

// Per trial id of one file: its hash (the one its tasks agree on; "" when
// none of its tasks has one) and a task that carries it.
struct TrialHash {
  std::string hash;
  const TaskRecord* example = nullptr;
};

std::map<std::string, TrialHash> TrialHashes(const RunRecords& run, const std::string& other_name) {
  std::vector<const TaskRecord*> without;
  int ok = 0;
  for (const TaskRecord& r : run.records) {
    if (r.status != "ok") continue;
    ++ok;
    if (r.trial_data_hash.empty()) without.push_back(&r);
  }
  if (!without.empty()) {
    HB_THROW(run.name, ": ", without.size(), " of ", ok,
             " succeeded tasks have no trial data hash (e.g. task ", without[0]->id, ", trial ",
             without[0]->trial_id, "): the file predates trial data hashes (written by ",
             run.code_version.empty() ? std::string("an unknown version") : run.code_version,
             "), so its trials cannot be matched with those of ", other_name,
             ". Rerun its experiment with this handbench into a new output directory (a rerun in "
             "the same directory keeps the finished tasks' old records), or, if its run directory "
             "still has its data/ files, run `handbench merge OUT_DIR` on it: the merge adds the "
             "hashes from the data files");
  }
  std::map<std::string, TrialHash> out;
  for (const TaskRecord& r : run.records) {
    TrialHash& t = out[r.trial_id];
    if (r.trial_data_hash.empty()) continue;
    if (t.hash.empty()) {
      t.hash = r.trial_data_hash;
      t.example = &r;
    } else if (t.hash != r.trial_data_hash) {
      HB_THROW(run.name, ": trial ", r.trial_id, " has two trial data hashes: ", t.hash,
               " (task ", t.example->id, ") and ", r.trial_data_hash, " (task ", r.id,
               "): the file mixes tasks run on different data under one trial id (e.g. merged "
               "from run directories of different code versions); rerun it");
    }
  }
  return out;
}

using TaskKey = std::tuple<std::string, std::string, std::string, std::string>;
TaskKey KeyOf(const TaskRecord& r) { return {r.sweep_label, r.detector, r.method, r.trial_id}; }

std::string DescribeKey(const TaskRecord& r) {
  return StrCat("trial ", r.trial_id, ", detector ", r.detector, ", method ", r.method,
                r.sweep_label.empty() ? std::string() : ", sweep " + r.sweep_label);
}

std::set<std::string> Detectors(const std::vector<TaskRecord>& records) {
  std::set<std::string> s;
  for (const TaskRecord& r : records) s.insert(r.detector);
  return s;
}
std::set<std::string> Methods(const std::vector<TaskRecord>& records) {
  std::set<std::string> s;
  for (const TaskRecord& r : records) s.insert(r.method);
  return s;
}

}  // namespace

void CompareRunsOptions::Check() const {
  if (out_dir.empty()) HB_THROW("compare: -o OUT_DIR is required (the directory the tables go to)");
  if (!correction.empty() && correction != "holm" && correction != "none")
    HB_THROW("compare: --correction '", correction, "' is not allowed; use holm or none");
}

namespace {

// How the trial ids of two runs match up by their trial data hashes.
struct TrialMatch {
  std::vector<std::string> shared;          // in both, equal hashes
  std::vector<std::string> only_new, only_baseline;
  std::vector<std::string> unchecked;       // in both, a hash missing (with why)
  std::vector<std::string> unchecked_ids;   // their trial ids
  std::vector<std::string> mismatched;      // in both, different hashes (with the hashes)
  const TaskRecord* mismatch_new = nullptr;       // a task of the first mismatched trial
  const TaskRecord* mismatch_baseline = nullptr;
};

TrialMatch MatchTrials(const std::map<std::string, TrialHash>& nh,
                       const std::map<std::string, TrialHash>& bh, const std::string& nn,
                       const std::string& bn) {
  TrialMatch m;
  for (const auto& [trial, h] : nh) {
    const auto it = bh.find(trial);
    if (it == bh.end()) {
      m.only_new.push_back(trial);
      continue;
    }
    if (h.hash.empty() || it->second.hash.empty()) {
      m.unchecked.push_back(StrCat(trial, " (no task of ", h.hash.empty() ? nn : bn,
                                   " loaded its data: all failed)"));
      m.unchecked_ids.push_back(trial);
      continue;
    }
    if (h.hash != it->second.hash) {
      m.mismatched.push_back(StrCat(trial, " (", h.hash, " in ", nn, ", ", it->second.hash, " in ",
                                    bn, ")"));
      if (m.mismatch_new == nullptr) {
        m.mismatch_new = h.example;
        m.mismatch_baseline = it->second.example;
      }
      continue;
    }
    m.shared.push_back(trial);
  }
  for (const auto& [trial, h] : bh)
    if (!nh.count(trial)) m.only_baseline.push_back(trial);
  return m;
}

// Throws when some trial ids have different data in the two runs, or none is in both.
void CheckTrialData(const TrialMatch& m, const std::map<std::string, TrialHash>& nh,
                    const std::map<std::string, TrialHash>& bh, const RunRecords& new_run,
                    const RunRecords& baseline_run) {
  const std::string& nn = new_run.name;
  const std::string& bn = baseline_run.name;
  auto ids_of = [](const std::map<std::string, TrialHash>& hashes) {
    std::vector<std::string> ids;
    for (const auto& [id, h] : hashes) ids.push_back(id);
    return ids;
  };
  if (!m.mismatched.empty()) {
    const std::string diff = ConfigDifference(*m.mismatch_new, nn, *m.mismatch_baseline, bn);
    HB_THROW(nn, " and ", bn, " do not share trial data: ", m.mismatched.size(), " of ",
             m.mismatched.size() + m.shared.size() + m.unchecked.size(),
             " trial ids in both files have different trial data hashes: ", FirstFew(m.mismatched),
             ". ",
             diff.empty()
                 ? StrCat("Their tasks' configs agree on the seed, data options, model and trial, "
                          "so the code that made the data differs (", nn, ": ",
                          new_run.code_version, "; ", bn, ": ", baseline_run.code_version, ")")
                 : StrCat("What differs in the tasks' configs (trial ", m.mismatch_new->trial_id,
                          "): ", diff),
             ". Run the new experiment on the baseline's data (the same seed and data block)");
  }
  if (m.shared.empty() && m.unchecked.empty()) {
    HB_THROW(nn, " and ", bn, " share no trial: no trial id is in both files (", nn, ": ",
             FirstFew(ids_of(nh), 3), "; ", bn, ": ", FirstFew(ids_of(bh), 3),
             "). Run the new experiment on the baseline's data (the same seed and data block)");
  }
}

// Detector labels name the same rows only with the same sweep point.
void CheckSweepLabels(const RunRecords& new_run, const RunRecords& baseline_run) {
  std::map<std::string, std::string> baseline_sweep;
  for (const TaskRecord& r : baseline_run.records) baseline_sweep.emplace(r.detector, r.sweep_label);
  for (const TaskRecord& r : new_run.records) {
    const auto it = baseline_sweep.find(r.detector);
    if (it != baseline_sweep.end() && it->second != r.sweep_label)
      HB_THROW("detector '", r.detector, "' is at sweep point '", r.sweep_label, "' in ",
               new_run.name, " and '", it->second, "' in ", baseline_run.name,
               ": the same label would name two rows; rename the detector in the new run");
  }
}

// The records of both runs on the `shared` trials, one per task key, sorted;
// *kept_once counts the tasks in both with the same id. Throws when a key has
// different task ids in the two runs.
std::vector<TaskRecord> MergeSharedRecords(const RunRecords& new_run,
                                           const RunRecords& baseline_run,
                                           const std::set<std::string>& shared, int* kept_once) {
  std::map<TaskKey, const TaskRecord*> merged;
  for (const TaskRecord& r : baseline_run.records)
    if (shared.count(r.trial_id)) merged.emplace(KeyOf(r), &r);
  *kept_once = 0;
  std::vector<std::string> conflicts;
  for (const TaskRecord& r : new_run.records) {
    if (!shared.count(r.trial_id)) continue;
    const auto [it, inserted] = merged.emplace(KeyOf(r), &r);
    if (inserted) continue;
    if (it->second->id == r.id) {
      ++*kept_once;
    } else {
      conflicts.push_back(StrCat(DescribeKey(r), ": task ", r.id, " in ", new_run.name, ", ",
                                 it->second->id, " in ", baseline_run.name));
    }
  }
  if (!conflicts.empty()) {
    HB_THROW(conflicts.size(),
             " task(s) are in both files under the same detector and method with different task "
             "ids (their effective configs differ: the experiment name, the data, or a detector or "
             "method option): ",
             FirstFew(conflicts, 3),
             ". Rename the detector or the method in the new run so that its tasks are rows or "
             "columns of their own");
  }
  std::vector<TaskRecord> records;
  for (const auto& [key, r] : merged) records.push_back(*r);
  std::sort(records.begin(), records.end(), [](const TaskRecord& a, const TaskRecord& b) {
    return std::tie(a.sweep_point, a.detector, a.method, a.trial_id, a.id) <
           std::tie(b.sweep_point, b.detector, b.method, b.trial_id, b.id);
  });
  return records;
}

}  // namespace

MergedRunRecords MergeRunRecords(const RunRecords& new_run, const RunRecords& baseline_run) {
  const std::string& nn = new_run.name;
  const std::string& bn = baseline_run.name;
  if (new_run.records.empty()) HB_THROW(nn, ": no task records (/tasks is empty): nothing to compare");
  if (baseline_run.records.empty())
    HB_THROW(bn, ": no task records (/tasks is empty): nothing to compare");
  const std::map<std::string, TrialHash> nh = TrialHashes(new_run, bn);
  const std::map<std::string, TrialHash> bh = TrialHashes(baseline_run, nn);

  const TrialMatch match = MatchTrials(nh, bh, nn, bn);
  CheckTrialData(match, nh, bh, new_run, baseline_run);
  CheckSweepLabels(new_run, baseline_run);
  MergedRunRecords out;
  out.shared_trials = match.shared;
  std::set<std::string> shared(out.shared_trials.begin(), out.shared_trials.end());
  shared.insert(match.unchecked_ids.begin(), match.unchecked_ids.end());
  int kept_once = 0;
  out.records = MergeSharedRecords(new_run, baseline_run, shared, &kept_once);

  out.notes.push_back(StrCat("Trials: ", out.shared_trials.size(), " trial id(s) are in both ", nn,
                             " and ", bn, " with equal trial data hashes; the tables pair them"));
  if (!match.only_new.empty())
    out.notes.push_back(
        StrCat("Trials only in ", nn, ", left out: ", FirstFew(match.only_new, 10)));
  if (!match.only_baseline.empty())
    out.notes.push_back(
        StrCat("Trials only in ", bn, ", left out: ", FirstFew(match.only_baseline, 10)));
  if (!match.unchecked.empty())
    out.notes.push_back(StrCat("Trials whose data could not be checked (their failed tasks are "
                               "counted as failed): ", FirstFew(match.unchecked, 10)));
  if (kept_once > 0)
    out.notes.push_back(StrCat(kept_once, " task(s) are in both files with the same task id (the "
                               "same effective config) and are counted once"));
  return out;
}

std::string ChooseCompareFactor(const std::vector<TaskRecord>& new_records,
                                const std::vector<TaskRecord>& baseline_records,
                                std::string* reason) {
  const std::set<std::string> nd = Detectors(new_records), bd = Detectors(baseline_records);
  const std::set<std::string> nm = Methods(new_records), bm = Methods(baseline_records);
  const bool detector = nd != bd && nm == bm;
  if (reason != nullptr) {
    *reason = StrCat(
        "Factor: ", detector ? "detector" : "method",
        " (the rule without --factor: detector when the two files' detector sets differ and their "
        "method sets are equal, else method; detectors ",
        SetText(nd), " vs ", SetText(bd), ", methods ", SetText(nm), " vs ", SetText(bm), ")");
  }
  return detector ? "detector" : "method";
}

namespace {

// a's names, then b's that a does not have.
std::vector<std::string> Union(std::vector<std::string> a, const std::vector<std::string>& b) {
  for (const std::string& x : b)
    if (std::find(a.begin(), a.end(), x) == a.end()) a.push_back(x);
  return a;
}

std::string BaseName(const std::string& path) { return fs::path(path).filename().string(); }

}  // namespace

CompareSummary CompareRuns(const std::string& new_path, const std::string& baseline_path,
                           const CompareRunsOptions& options, std::ostream& log) {
  options.Check();
  const ResultFile new_file = ResultFile::Open(new_path);
  const ResultFile baseline_file = ResultFile::Open(baseline_path);
  RunRecords nr, br;
  // Base names keep the tables independent of where the files lie; with
  // the same base name, the parent directory too, then the paths as given.
  nr.name = BaseName(new_path);
  br.name = BaseName(baseline_path);
  if (nr.name == br.name) {  // e.g. two runs' results.h5: "a/results.h5", "b/results.h5"
    nr.name = (fs::path(new_path).parent_path().filename() / nr.name).string();
    br.name = (fs::path(baseline_path).parent_path().filename() / br.name).string();
  }
  if (nr.name == br.name) {
    nr.name = new_path;
    br.name = baseline_path;
  }
  const RunMetadata nmeta = new_file.ReadMeta();
  const RunMetadata bmeta = baseline_file.ReadMeta();
  nr.code_version = nmeta.code_version;
  br.code_version = bmeta.code_version;
  nr.records = ReadTaskRecords(new_file);
  br.records = ReadTaskRecords(baseline_file);
  const MergedRunRecords merged = MergeRunRecords(nr, br);

  CompareSummary summary;
  std::string factor_reason;
  const std::string automatic = ChooseCompareFactor(nr.records, br.records, &factor_reason);
  summary.factor = options.factor.empty() ? automatic : options.factor;
  if (!options.factor.empty()) factor_reason = StrCat("Factor: ", options.factor, " (--factor)");

  const RecordedConfig nc = ReadRecordedConfig(new_file, nmeta);
  const RecordedConfig bc = ReadRecordedConfig(baseline_file, bmeta);
  Table2Options t;
  t.factor = summary.factor;
  t.gc_metric = ChooseGcMetric(merged.records);
  // The baseline: given; else a recorded one of the same factor; else, for
  // detectors, the baseline file's first detector.
  std::string baseline_reason;
  if (!options.baseline.empty()) {
    t.baseline = options.baseline;
    baseline_reason = "--baseline";
  } else if (bc.factor == t.factor && !bc.baseline.empty()) {
    t.baseline = bc.baseline;
    baseline_reason = StrCat(br.name, "'s compare.baseline");
  } else if (nc.factor == t.factor && !nc.baseline.empty()) {
    t.baseline = nc.baseline;
    baseline_reason = StrCat(nr.name, "'s compare.baseline");
  } else if (t.factor == "detector") {
    std::set<std::string> names;  // detector names of the baseline file's tasks
    for (const TaskRecord& r : br.records) names.insert(DetectorBase(r.detector));
    for (const std::string& d : bc.detectors) {
      if (names.count(d)) {
        t.baseline = d;
        break;
      }
    }
    if (t.baseline.empty() && !names.empty()) t.baseline = *names.begin();
    baseline_reason = StrCat("the first detector of ", br.name);
  }
  t.tests = !options.tests.empty() ? options.tests
            : !bc.tests.empty()    ? bc.tests
                                   : std::vector<std::string>{"paired_t"};
  t.correction = !options.correction.empty() ? options.correction : bc.correction;
  t.metrics = !options.metrics.empty() ? options.metrics : bc.metrics;
  t.method_order = Union(bc.methods, nc.methods);
  t.detector_order = Union(bc.detectors, nc.detectors);
  const std::string source = StrCat(nr.name, " (new run) and ", br.name, " (baseline run)");
  Table2 table = BuildTable2(merged.records, t, source);
  std::vector<std::string> notes = {factor_reason + "."};
  if (!baseline_reason.empty())
    notes.push_back(StrCat("Baseline: ", t.baseline, " (", baseline_reason, ")."));
  for (const std::string& n : merged.notes) notes.push_back(n + ".");
  if (t.gc_metric != "gc_10px")
    notes.push_back("GC column: the tasks have no GC at 10 px (metrics.gc_thresholds_px), so it is " +
                    t.gc_metric + ", the largest threshold they have.");
  table.notes.insert(table.notes.begin(), notes.begin(), notes.end());

  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  if (ec || !fs::is_directory(options.out_dir))
    HB_THROW(options.out_dir, ": cannot create the output directory: ", ec.message());
  const std::string stem = ReportTableStem(t.factor);
  summary.files = {stem + ".md", stem + ".tex", stem + ".csv"};
  WriteTextFileAtomically(options.out_dir + "/" + summary.files[0], Table2Markdown(table));
  WriteTextFileAtomically(options.out_dir + "/" + summary.files[1], Table2Latex(table));
  WriteTextFileAtomically(options.out_dir + "/" + summary.files[2], Table2Csv(table));
  summary.notes = notes;
  for (const std::string& n : notes) log << "compare: " << n << "\n";
  log << "compare: wrote " << Join(summary.files, ", ") << " to " << options.out_dir << "\n";
  return summary;
}

void ExportTaskRecords(const std::string& results_path, const std::string& out_path,
                       std::ostream& log) {
  const ResultFile in = ResultFile::Open(results_path);
  RunMetadata meta = in.ReadMeta();
  const std::string effective = in.ReadEffectiveConfig();
  const std::vector<TaskRecord> records = ReadTaskRecords(in);
  if (records.empty())
    HB_THROW(results_path, ": no task records (/tasks is empty): nothing to export");
  meta.kind = "tasks";
  AtomicWrite(out_path, [&](ResultFile& out) {
    out.WriteMeta(meta);
    if (!effective.empty()) out.WriteEffectiveConfig(effective);
    for (const TaskRecord& r : records) out.WriteTaskRecord(r);
  });
  log << "export-tasks: " << records.size() << " task records of " << results_path << " -> "
      << out_path << " (" << fs::file_size(out_path) << " bytes)\n";
}

}  // namespace hb
