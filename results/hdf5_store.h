#pragma once

// The HDF5 store for datasets and results (schema: docs/hdf5_schema.md).
// Files are readable with h5py alone: every array is a plain dataset with its
// unit in a "units" attribute, names are variable-length UTF-8 string
// attributes, and no object records a creation time, so the same content
// gives byte-identical files.
//
//   /meta                         attributes: config (YAML), effective_config, seed,
//                                 code version, dependencies
//   /rig                          the experiment's rig (one group per camera)
//   /trials/<id>                  attributes: subject, task, video_paths (recordings)
//   /trials/<id>/rig              (only when the trial has its own rig)
//   /trials/<id>/keypoints        names, edges, hand indices
//   /trials/<id>/ground_truth     synthetic trials only
//   /trials/<id>/detections/<detector>
//   /trials/<id>/results/<detector>/<method>
//   /tasks/<task id>              one TaskRecord (status, metrics, notes, GC curve)

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "core/data.h"
#include "core/keypoint_set.h"

namespace hb {

// What produced a file: recorded in /meta.
struct RunMetadata {
  // Attribute `config`. What it holds depends on `kind`: "results" (the
  // merged results.h5): the experiment YAML as written (sweep included);
  // "task" (OUT/tasks/<id>.h5): the task's effective config (TaskSpec::
  // effective_config, defaults filled in); "data" (OUT/data/<id>.h5): the
  // part of it that determines the detections; "dataset": what synth wrote.
  std::string config_yaml;
  uint64_t seed = 0;
  std::string code_version;  // handbench version + git revision
  std::vector<std::pair<std::string, std::string>> dependency_versions;
  // "dataset" (handbench synth), "results" (merged handbench run), "task" or
  // "data" (the runner's per-task and per-detections files).
  std::string kind;
};

// One task of a run (trial x detector x method x sweep point) and what it
// measured. Stored at /tasks/<id> in task files and in the combined file.
struct TaskRecord {
  std::string id;            // stable id of the effective config
  std::string trial_id;
  std::string subject;
  std::string task;
  std::string detector;      // detector label (with "@p<k>" under a sweep)
  std::string method;
  int sweep_point = 0;
  std::string sweep_label;   // "detectors.0.epe_px=2" or ""
  std::string status;        // "ok" or "failed"
  std::string error;         // the failure's message ("" when ok)
  // The method's iterative solves and how many stopped without meeting their
  // convergence test (SolverSummary; 0 / 0 for methods without solves or
  // for failed tasks). A task converged when solves_not_converged == 0.
  int solves = 0;
  int solves_not_converged = 0;
  bool converged() const { return solves_not_converged == 0; }
  std::string config_yaml;   // the task's effective config
  // Content hash of the trial's data as the runner loaded it (16 hex digits,
  // core/trial_hash.h TrialDataHash): equal in two files when a trial id
  // names the same data, whatever the experiments are called. "" in files
  // written before it was stored (attribute `trial_data_hash` absent).
  std::string trial_data_hash;
  // Scalar metrics by name ("gc10", "pixel_mpjpe_mm", "true_mpjpe_hand_mm",
  // ...); units are in the names. A metric that could not be computed is
  // absent and explained in `notes`.
  std::vector<std::pair<std::string, double>> metrics;
  std::vector<std::string> notes;
  // The GC curve (paper Fig. 5): q(d, lambda) at curve_thresholds_px.
  std::vector<double> gc_curve_thresholds_px;
  std::vector<double> gc_curve;
  double wall_seconds = 0;   // excluded from determinism checks
};

class ResultFile {
 public:
  ~ResultFile();
  ResultFile(ResultFile&&) noexcept;
  ResultFile& operator=(ResultFile&&) noexcept;

  // Creates (truncates) a file for writing. Throws hb::Error naming the path
  // when it cannot be created (missing directory, no permission, disk full).
  static ResultFile Create(const std::string& path);
  // Opens an existing file read-only. A missing, truncated or non-HDF5 file is
  // an hb::Error naming the path.
  static ResultFile Open(const std::string& path);

  const std::string& path() const { return path_; }

  void WriteMeta(const RunMetadata& meta);
  RunMetadata ReadMeta() const;
  // /meta attribute `effective_config`: the whole experiment with every
  // default filled in (EffectiveExperimentYaml, experiments/
  // effective_config.h), next to `config` as written; the merge writes it
  // into results.h5. Call after WriteMeta (which removes a stale one).
  // Reading returns "" when the file has none (task and data files, whose
  // `config` is already effective, and files written before it existed).
  void WriteEffectiveConfig(const std::string& yaml);
  std::string ReadEffectiveConfig() const;

  // The experiment's rig at /rig.
  void WriteRig(const Rig& rig);
  Rig ReadRig() const;

  // A whole trial: info, keypoints, its rig (at /trials/<id>/rig unless it
  // equals /rig), ground truth and detections.
  void WriteTrial(const Trial& trial);
  Trial ReadTrial(const std::string& trial_id) const;
  std::vector<std::string> TrialIds() const;

  // Attribute `trial_data_hash` of /trials/<id> (written after WriteTrial):
  // the trial's TrialDataHashHex (core/trial_hash.h), as in its tasks'
  // records. Reading returns "" when the trial has none (datasets, files
  // written before it existed); a value that is not 16 lowercase hex digits
  // is an hb::Error naming the file and trial.
  void WriteTrialDataHash(const std::string& trial_id, const std::string& hash);
  std::string ReadTrialDataHash(const std::string& trial_id) const;

  void WriteObservations(const std::string& trial_id, const std::string& detector,
                         const Observations2D& observations);
  Observations2D ReadObservations(const std::string& trial_id, const std::string& detector) const;
  // The detector's notes on one trial (Detector::DetectWithNotes), attribute
  // `notes` of the detections group, written after WriteObservations; an
  // absent attribute reads as no notes.
  void WriteDetectionNotes(const std::string& trial_id, const std::string& detector,
                           const std::vector<std::string>& notes);
  std::vector<std::string> ReadDetectionNotes(const std::string& trial_id,
                                              const std::string& detector) const;
  std::vector<std::string> Detectors(const std::string& trial_id) const;

  void WriteReconstruction(const std::string& trial_id, const std::string& detector,
                           const std::string& method, const Reconstruction& reconstruction);
  Reconstruction ReadReconstruction(const std::string& trial_id, const std::string& detector,
                                    const std::string& method) const;
  std::vector<std::string> Methods(const std::string& trial_id, const std::string& detector) const;

  void WriteTaskRecord(const TaskRecord& record);
  TaskRecord ReadTaskRecord(const std::string& task_id) const;
  std::vector<std::string> TaskIds() const;

  // Flushes everything to disk (also done on destruction).
  void Flush();

 private:
  ResultFile(std::string path, int64_t file_id, bool writable);
  std::string path_;
  int64_t file_ = -1;  // hid_t
  bool writable_ = false;
};

}  // namespace hb
