#include "experiments/export_command.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/text_file.h"
#include "experiments/trc.h"
#include "results/hdf5_store.h"
#include "results/report.h"

namespace hb {

namespace fs = std::filesystem;

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

// A path component from a trial, detector or method name: the characters a
// file name can hold everywhere kept, others (path separators, spaces) '_'.
std::string FileNamePart(const std::string& name) {
  std::string out = name;
  for (char& c : out)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' ||
          c == '@' || c == '='))
      c = '_';
  if (out.empty() || out == "." || out == "..") out = "_" + out;
  return out;
}

std::string Joined(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out.empty() ? "(none)" : out;
}

void CheckOptions(const ExportOptions& options) {
  if (options.formats.empty()) HB_THROW("--format: give at least one of trc, mot, csv");
  for (const std::string& f : options.formats)
    if (f != "trc" && f != "mot" && f != "csv")
      HB_THROW("--format: '", f, "' (known: trc, mot, csv)");
  if (options.axes != "opensim" && options.axes != "world")
    HB_THROW("--axes: '", options.axes, "' (known: opensim, world)");
  if (options.trc_units != "m" && options.trc_units != "mm")
    HB_THROW("--trc-units: '", options.trc_units, "' (known: m, mm)");
}

bool Wants(const ExportOptions& options, const std::string& format) {
  return std::find(options.formats.begin(), options.formats.end(), format) !=
         options.formats.end();
}

// Keeps the names matching `only` ("" = all); an unknown name is an error.
std::vector<std::string> Select(const std::vector<std::string>& names, const std::string& only,
                                const std::string& what, const std::string& where) {
  if (only.empty()) return names;
  if (std::find(names.begin(), names.end(), only) == names.end())
    HB_THROW(where, ": no ", what, " '", only, "' (this file holds: ", Joined(names), ")");
  return {only};
}

double FpsOf(const std::vector<double>& times_s) {
  if (times_s.size() < 2) return 0;
  return (times_s.size() - 1) / (times_s.back() - times_s.front());
}

void WriteTrcFile(const Points3D& world_points, const KeypointSet& keypoints,
                  const std::vector<double>& times_s, const ExportOptions& options,
                  const std::string& path) {
  TrcData trc;
  trc.data_rate_hz = FpsOf(times_s);
  trc.units = options.trc_units;
  trc.markers = keypoints.names();
  trc.times_s = times_s;
  for (int t = 0; t < world_points.num_frames(); ++t) trc.frame_numbers.push_back(t + 1);
  trc.points = options.axes == "opensim" ? WorldToOpenSimTrc(world_points) : world_points;
  WriteTrc(trc, fs::path(path).filename().string(), path);
}

}  // namespace

void WriteMot(const MotCoordinates& coordinates, const std::vector<double>& times_s,
              const std::string& name, const std::string& path,
              std::vector<std::string>* left_out) {
  const size_t num_q = coordinates.names.size();
  const size_t num_t = times_s.size();
  if (coordinates.kinds.size() != num_q ||
      (!coordinates.determinacy.empty() && coordinates.determinacy.size() != num_q) ||
      coordinates.values.size() != num_t * num_q)
    HB_THROW(path, ": ", num_q, " coordinate names, ", coordinates.kinds.size(), " kinds, ",
             coordinates.determinacy.size(), " determinacies and ", coordinates.values.size(),
             " values for ", num_t, " frames");
  std::vector<size_t> columns;
  for (size_t q = 0; q < num_q; ++q) {
    const CoordinateKind kind = coordinates.kinds[q];
    const std::string& n = coordinates.names[q];
    if (kind == CoordinateKind::kBallRotation || kind == CoordinateKind::kFreeRotation) {
      if (left_out) left_out->push_back(n + " (a rotation-vector component, not an OpenSim coordinate)");
      continue;
    }
    if (!coordinates.determinacy.empty() && coordinates.determinacy[q] == Determinacy::kUnobserved) {
      if (left_out) left_out->push_back(n + " (unobserved: held at its neutral value, not a result)");
      continue;
    }
    if (n.empty() || n.find_first_of(" \t\r\n") != std::string::npos)
      HB_THROW(path, ": coordinate name '", n, "' is empty or holds white space");
    columns.push_back(q);
  }
  std::ostringstream out;
  out.precision(17);
  out << name << "\nversion=1\nnRows=" << num_t << "\nnColumns=" << columns.size() + 1
      << "\ninDegrees=yes\n\n"
      << "Units are S.I. units (second, meters, Newtons, ...)\n"
      << "Angles are in degrees.\n\nendheader\ntime";
  for (size_t q : columns) out << "\t" << coordinates.names[q];
  out << "\n";
  for (size_t t = 0; t < num_t; ++t) {
    out << times_s[t];
    for (size_t q : columns) {
      const double v = coordinates.values[t * num_q + q];
      const bool angle = CoordinateKindUnit(coordinates.kinds[q]) == CoordinateUnit::kRadian;
      out << "\t";
      // OpenSim's Storage reads "nan" as NaN (a frame the fit left out).
      if (std::isfinite(v))
        out << (angle ? v * kRadToDeg : v);
      else
        out << "nan";
    }
    out << "\n";
  }
  WriteTextFileAtomically(path, out.str());
}

namespace {

void LogWrote(std::ostream& log, const std::string& path) { log << "wrote " << path << "\n"; }

// Frame times: the trial's detections carry them (empty when none do).
std::vector<double> TrialTimes(const Trial& trial) {
  for (const auto& [name, obs] : trial.observations)
    if (!obs.timestamps_s().empty()) return obs.timestamps_s();
  return {};
}

// The ground truth's keypoints (.trc) and coordinates (.mot) into trial_dir.
void ExportGroundTruth(const Trial& trial, const std::vector<double>& trial_times,
                       const fs::path& trial_dir, const std::string& where,
                       const ExportOptions& options, std::ostream& log) {
  const GroundTruth& gt = *trial.ground_truth;
  const int num_frames = gt.keypoints_in_world.num_frames();
  if (static_cast<int>(trial_times.size()) != num_frames)
    HB_THROW(where, ": ground truth has ", num_frames, " frames, the detections ",
             trial_times.size(), " timestamps");
  fs::create_directories(trial_dir);
  if (Wants(options, "trc")) {
    const std::string path = (trial_dir / "ground_truth.trc").string();
    WriteTrcFile(gt.keypoints_in_world, trial.keypoints, trial_times, options, path);
    LogWrote(log, path);
  }
  if (Wants(options, "mot") && !gt.joint_names.empty()) {
    const std::string path = (trial_dir / "ground_truth.mot").string();
    if (gt.joint_kinds.size() != gt.joint_names.size())
      HB_THROW(where, ": ground truth has no coordinate kinds (a file from before they were "
                      "stored); cannot tell angles from lengths");
    std::vector<std::string> left_out;
    WriteMot({gt.joint_names, gt.joint_kinds, {}, gt.joint_angles}, trial_times, "Coordinates",
             path, &left_out);
    LogWrote(log, path);
    for (const std::string& l : left_out) log << "  left out " << l << "\n";
  }
}

// One CSV row per frame and keypoint of a reconstruction; `prefix` holds its
// trial, detector and method fields.
void WriteCsvRows(const Reconstruction& r, const KeypointSet& keypoints,
                  const std::vector<double>& times, const std::string& prefix, std::ostream& csv) {
  const int num_frames = r.keypoints_in_world.num_frames();
  const int num_points = r.keypoints_in_world.num_points();
  for (int t = 0; t < num_frames; ++t)
    for (int j = 0; j < num_points; ++j) {
      const Eigen::Vector3d p = r.keypoints_in_world.at(t, j);
      csv << prefix << t << "," << times[t] << "," << CsvField(keypoints.Name(j));
      for (int k = 0; k < 3; ++k) {
        csv << ",";
        if (std::isfinite(p[k])) csv << p[k];
      }
      csv << "," << PointStatusName(r.status(t, j)) << ",";
      if (!r.point_confidence.empty())
        csv << r.point_confidence[static_cast<size_t>(t) * num_points + j];
      csv << "\n";
    }
}

// Which reconstruction of a trial is exported.
struct ReconstructionId {
  const std::string& trial;
  const std::string& detector;
  const std::string& method;
};

// One reconstruction: .trc and .mot under trial_dir/<detector>/, rows of the CSV.
void ExportReconstruction(const Reconstruction& r, const Trial& trial, const ReconstructionId& id,
                          const std::vector<double>& times, const fs::path& trial_dir,
                          const std::string& where, const ExportOptions& options,
                          std::ostream& csv, std::ostream& log) {
  const std::string rwhere = StrCat(where, ", detector ", id.detector, ", method ", id.method);
  const int num_frames = r.keypoints_in_world.num_frames();
  const int num_points = r.keypoints_in_world.num_points();
  if (static_cast<int>(times.size()) != num_frames)
    HB_THROW(rwhere, ": ", num_frames, " reconstructed frames, the detections have ",
             times.size(), " timestamps");
  if (num_points != trial.keypoints.size())
    HB_THROW(rwhere, ": ", num_points, " reconstructed points, the trial has ",
             trial.keypoints.size(), " keypoints");
  const fs::path dir = trial_dir / FileNamePart(id.detector);
  if (Wants(options, "trc") || (Wants(options, "mot") && !r.joint_names.empty()))
    fs::create_directories(dir);
  if (Wants(options, "trc")) {
    const std::string path = (dir / (FileNamePart(id.method) + ".trc")).string();
    WriteTrcFile(r.keypoints_in_world, trial.keypoints, times, options, path);
    LogWrote(log, path);
  }
  if (Wants(options, "mot") && !r.joint_names.empty()) {
    if (r.joint_kinds.size() != r.joint_names.size())
      HB_THROW(rwhere, ": no coordinate kinds (a file from before they were stored); "
                       "cannot tell angles from lengths");
    const std::string path = (dir / (FileNamePart(id.method) + ".mot")).string();
    std::vector<std::string> left_out;
    WriteMot({r.joint_names, r.joint_kinds, r.joint_determinacy, r.joint_angles}, times,
             "Coordinates", path, &left_out);
    LogWrote(log, path);
    for (const std::string& l : left_out) log << "  left out " << l << "\n";
  }
  if (Wants(options, "csv")) {
    const std::string prefix =
        StrCat(CsvField(id.trial), ",", CsvField(id.detector), ",", CsvField(id.method), ",");
    WriteCsvRows(r, trial.keypoints, times, prefix, csv);
  }
}

// Every selected reconstruction of one trial (and its ground truth when no
// detector or method is selected); returns how many reconstructions.
int ExportTrial(const ResultFile& file, const std::string& results_path,
                const std::string& trial_id, const std::string& out_dir,
                const ExportOptions& options, std::ostream& csv, std::ostream& log) {
  const Trial trial = file.ReadTrial(trial_id);
  const fs::path trial_dir = fs::path(out_dir) / FileNamePart(trial_id);
  const std::string where = StrCat(results_path, ": trial ", trial_id);
  const std::vector<double> trial_times = TrialTimes(trial);
  if (trial.ground_truth && options.detector.empty() && options.method.empty())
    ExportGroundTruth(trial, trial_times, trial_dir, where, options, log);

  int reconstructions = 0;
  const std::vector<std::string> detectors =
      Select(file.Detectors(trial_id), options.detector, "detector", where);
  for (const std::string& detector : detectors) {
    const std::vector<std::string> all_methods = file.Methods(trial_id, detector);
    if (!options.method.empty() &&
        std::find(all_methods.begin(), all_methods.end(), options.method) == all_methods.end())
      continue;  // this detector has no result of the method (e.g. it failed)
    const std::vector<std::string> methods =
        options.method.empty() ? all_methods : std::vector<std::string>{options.method};
    const auto obs = trial.observations.find(detector);
    const std::vector<double>& times =
        obs != trial.observations.end() && !obs->second.timestamps_s().empty()
            ? obs->second.timestamps_s()
            : trial_times;
    for (const std::string& method : methods) {
      const Reconstruction r = file.ReadReconstruction(trial_id, detector, method);
      ++reconstructions;
      ExportReconstruction(r, trial, {trial_id, detector, method}, times, trial_dir, where,
                           options, csv, log);
    }
  }
  return reconstructions;
}

}  // namespace

void ExportResults(const std::string& results_path, const std::string& out_dir,
                   const ExportOptions& options, std::ostream& log) {
  CheckOptions(options);
  const ResultFile file = ResultFile::Open(results_path);
  const std::vector<std::string> trial_ids =
      Select(file.TrialIds(), options.trial, "trial", results_path);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) HB_THROW(out_dir, ": cannot create the output directory: ", ec.message());

  // The CSV can be large (every frame x keypoint of every reconstruction):
  // streamed to a temporary file, moved into place at the end.
  const std::string csv_path = (fs::path(out_dir) / "reconstructions.csv").string();
  const std::string csv_tmp = csv_path + ".tmp";
  std::ofstream csv;
  if (Wants(options, "csv")) {
    csv.open(csv_tmp, std::ios::binary | std::ios::trunc);
    if (!csv) HB_THROW(csv_tmp, ": cannot create it");
    csv.precision(17);
    csv << "trial,detector,method,frame,time_s,keypoint,x_m,y_m,z_m,status,confidence\n";
  }
  struct RemoveTmp {
    const std::string& path;
    bool keep = false;
    ~RemoveTmp() {
      std::error_code ignored;
      if (!keep) fs::remove(path, ignored);
    }
  } remove_tmp{csv_tmp};
  int reconstructions = 0;
  for (const std::string& trial_id : trial_ids)
    reconstructions += ExportTrial(file, results_path, trial_id, out_dir, options, csv, log);
  if (reconstructions == 0)
    HB_THROW(results_path, ": nothing to export: no reconstructions",
             options.method.empty() ? "" : StrCat(" of method '", options.method, "'"),
             " (a dataset from `handbench synth` holds none; export a run's results.h5)");
  if (Wants(options, "csv")) {
    csv.close();
    if (!csv) HB_THROW(csv_tmp, ": cannot write it (disk full?)");
    fs::rename(csv_tmp, csv_path, ec);
    if (ec) HB_THROW(csv_path, ": cannot move into place: ", ec.message());
    remove_tmp.keep = true;
    LogWrote(log, csv_path);
  }
}

}  // namespace hb
