#include "experiments/detector_stats_commands.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/text_file.h"
#include "core/options.h"
#include "experiments/runner.h"
#include "experiments/synthetic_source.h"
#include "methods/robust_triangulation.h"

namespace hb {

namespace fs = std::filesystem;

namespace {

// Fixed-precision text, "" for NaN (CSV) or "-" (Markdown).
std::string Num(double x, int decimals, const char* nan_text = "") {
  if (!std::isfinite(x)) return nan_text;
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, x);
  return buf;
}
std::string Md(double x, int decimals) { return Num(x, decimals, "-"); }

ConfidenceErrorOptions StatsOptions(double gross, const DetectorStatsOptions& o) {
  ConfidenceErrorOptions s;
  s.gross_threshold = gross;
  s.confident_threshold = o.confident_threshold;
  return s;
}

// Appends the values of `e` and the matching confidences.
void Append(const DetectionErrors& e, const std::vector<double>& confidence,
            std::vector<double>* conf_out, std::vector<double>* err_out) {
  conf_out->insert(conf_out->end(), confidence.begin(), confidence.end());
  err_out->insert(err_out->end(), e.values.begin(), e.values.end());
}

}  // namespace

void DetectorStatsOptions::Check() const {
  if (!(gross_px > 0) || !std::isfinite(gross_px))
    HB_THROW("--gross-px ", FormatDouble(gross_px), ": must be a finite number > 0 (pixels)");
  if (!(gross_fraction > 0) || !std::isfinite(gross_fraction))
    HB_THROW("--gross-fraction ", FormatDouble(gross_fraction),
             ": must be a finite number > 0 (fraction of the view size)");
  if (!(confident_threshold >= 0 && confident_threshold <= 1))
    HB_THROW("--confident ", FormatDouble(confident_threshold), ": must be in [0, 1]");
  if (!(reference_min_confidence >= 0 && reference_min_confidence <= 1))
    HB_THROW("--reference-min-confidence ", FormatDouble(reference_min_confidence),
             ": must be in [0, 1]");
}

Points3D RobustTriangulatePoints(const Rig& rig, const Observations2D& observations) {
  RobustTriangulationOptions o;
  o.num_threads = 1;  // the callers run cameras one after another; results do not depend on it
  const RobustTriangulationMethod method(o);
  MethodInput in;
  in.observations = &observations;
  in.rig = &rig;
  Reconstruction rec = method.Reconstruct(in);
  Points3D& p = rec.keypoints_in_world;
  for (int t = 0; t < p.num_frames(); ++t)
    for (int j = 0; j < p.num_points(); ++j)
      if (rec.status(t, j) != PointStatus::kValid)
        p.at(t, j) = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  return std::move(rec.keypoints_in_world);
}

std::vector<int> ViewSizeKeypoints(const KeypointSet& keypoints) {
  if (!keypoints.hand_indices().empty()) return keypoints.hand_indices();
  std::vector<int> all(keypoints.size());
  for (int j = 0; j < keypoints.size(); ++j) all[j] = j;
  return all;
}

TrialDetectorErrors ComputeTrialDetectorErrors(const Trial& trial,
                                               const Observations2D& observations,
                                               double fps_hz,
                                               const DetectorStatsOptions& options) {
  TrialDetectorErrors e;
  e.trial = trial.id;
  e.fps_hz = fps_hz;
  e.observations = observations;
  e.confidence = Confidences(observations);
  e.view_size_px = ViewSizesPx(observations, ViewSizeKeypoints(observations.keypoints()));
  AgreementOptions ao;
  ao.min_confidence = options.reference_min_confidence;
  ao.confidence_weights = options.reference_confidence_weights;
  std::vector<double> reference;
  e.agreement_px =
      AgreementErrors(trial.rig, observations, RobustTriangulatePoints, ao, &reference);
  e.agreement_norm = NormalisedErrors(e.agreement_px, e.view_size_px);
  e.debiased_px = TrackDebiasedErrors(observations, reference);
  e.debiased_norm = NormalisedErrors(e.debiased_px, e.view_size_px);
  if (trial.ground_truth) {
    e.has_ground_truth = true;
    e.ground_truth_px =
        GroundTruthErrors(trial.rig, observations, trial.ground_truth->keypoints_in_world);
    e.ground_truth_norm = NormalisedErrors(e.ground_truth_px, e.view_size_px);
  }
  return e;
}

std::vector<DetectorStatsRow> DetectorStatsRows(const std::vector<TrialDetectorErrors>& errors,
                                                const DetectorStatsOptions& options) {
  std::vector<DetectorStatsRow> rows;
  std::vector<std::string> detectors;
  for (const TrialDetectorErrors& e : errors)
    if (std::find(detectors.begin(), detectors.end(), e.detector) == detectors.end())
      detectors.push_back(e.detector);
  struct Source {
    const char* errors;
    const char* unit;
    DetectionErrors TrialDetectorErrors::*member;
    bool ground_truth;
  };
  const Source sources[] = {
      {"ground_truth", "px", &TrialDetectorErrors::ground_truth_px, true},
      {"ground_truth", "size", &TrialDetectorErrors::ground_truth_norm, true},
      {"agreement", "px", &TrialDetectorErrors::agreement_px, false},
      {"agreement", "size", &TrialDetectorErrors::agreement_norm, false},
      {"agreement_debiased", "px", &TrialDetectorErrors::debiased_px, false},
      {"agreement_debiased", "size", &TrialDetectorErrors::debiased_norm, false},
  };
  for (const std::string& det : detectors) {
    for (const Source& src : sources) {
      const double gross = std::string(src.unit) == "px" ? options.gross_px : options.gross_fraction;
      std::vector<double> all_conf, all_err;
      std::vector<GrossRunStats> all_runs;
      int trials = 0;
      double fps = 0;
      for (const TrialDetectorErrors& e : errors) {
        if (e.detector != det || (src.ground_truth && !e.has_ground_truth)) continue;
        const DetectionErrors& v = e.*(src.member);
        DetectorStatsRow r;
        r.trial = e.trial;
        r.detector = det;
        r.errors = src.errors;
        r.unit = src.unit;
        r.gross_threshold = gross;
        r.fps_hz = e.fps_hz;
        r.stats = ConfidenceErrorStatistics(e.confidence, v.values, StatsOptions(gross, options));
        r.runs = GrossErrorRuns(v, gross);
        rows.push_back(r);
        Append(v, e.confidence, &all_conf, &all_err);
        all_runs.push_back(r.runs);
        fps = e.fps_hz;
        ++trials;
      }
      if (trials == 0) continue;
      DetectorStatsRow r;
      r.trial = "(all)";
      r.detector = det;
      r.errors = src.errors;
      r.unit = src.unit;
      r.gross_threshold = gross;
      r.fps_hz = fps;
      r.stats = ConfidenceErrorStatistics(all_conf, all_err, StatsOptions(gross, options));
      r.runs = MergeGrossRuns(all_runs);
      rows.push_back(r);
    }
  }
  return rows;
}

DetectorStatsReport ComputeDetectorStats(const ExperimentSpec& spec, const Plugins& plugins,
                                         const DetectorStatsOptions& options, std::ostream& log) {
  options.Check();
  const ExpandedExperiment expanded = ExpandTasks(spec, plugins);
  const bool has_sweep = !spec.sweep.empty();
  const TrialSource trials = MakeTrialSource();
  std::map<std::string, std::shared_ptr<Trial>> trial_cache;
  std::set<std::string> done;
  std::vector<TrialDetectorErrors> errors;
  DetectorStatsReport report;
  report.experiment = spec.name;
  report.config_path = spec.file;
  report.options = options;
  for (const TaskSpec& t : expanded.tasks) {
    const ExperimentSpec& point = expanded.points[t.sweep_point];
    const std::string det_key = t.detections_id;
    if (!done.insert(det_key).second) continue;
    auto& trial = trial_cache[t.trial_data_id];
    if (!trial) trial = std::make_shared<Trial>(trials(point, t));
    const Observations2D obs = DetectOnTrial(point, t, *trial, plugins);
    TrialDetectorErrors e = ComputeTrialDetectorErrors(*trial, obs, point.data.fps_hz, options);
    e.detector = DetectorLabel(t, has_sweep);
    report.view_sizes.push_back({e.trial, e.detector, trial->rig.Names(), e.view_size_px});
    log << "detector-stats: " << t.trial_id << " " << e.detector << "\n";
    errors.push_back(std::move(e));
  }
  report.rows = DetectorStatsRows(errors, options);
  return report;
}

namespace {

// detector_stats.csv (one row per trial, detector, errors and unit) and
// detector_stats_bins.csv (one row per confidence bin of each, rank and fixed bins).
void StatsCsv(const DetectorStatsReport& report, std::string* csv_text, std::string* bins_text) {
  std::ostringstream csv;
  csv << "trial,detector,errors,unit,n,excluded,spearman,auroc_gross,gross_threshold,gross,"
         "gross_share,gross_confident_share,confident_share,mean,median,p75,p90,runs,"
         "mean_run_frames,mean_run_s,share_gross_in_runs_ge2,share_gross_in_runs_ge5,"
         "max_run_frames,fps_hz\n";
  std::ostringstream bins;
  bins << "trial,detector,errors,unit,binning,bin,lo,hi,n,confidence_median,median,p75,p90,"
          "gross_share\n";
  for (const DetectorStatsRow& r : report.rows) {
    const ConfidenceErrorStats& s = r.stats;
    const int d = r.unit == "px" ? 3 : 5;
    csv << r.trial << "," << r.detector << "," << r.errors << "," << r.unit << "," << s.n << ","
        << s.excluded << "," << Num(s.spearman, 4) << "," << Num(s.auroc_gross, 4) << ","
        << FormatDouble(r.gross_threshold) << "," << s.gross << "," << Num(s.gross_share, 5)
        << "," << Num(s.gross_confident_share, 4) << "," << Num(s.confident_share, 4) << ","
        << Num(s.error_mean, d) << "," << Num(s.error_median, d) << "," << Num(s.error_p75, d)
        << "," << Num(s.error_p90, d) << "," << r.runs.runs << ","
        << Num(r.runs.mean_run_frames, 3) << "," << Num(r.runs.mean_run_frames / r.fps_hz, 4)
        << "," << Num(r.runs.share_in_runs_ge2, 4) << "," << Num(r.runs.share_in_runs_ge5, 4)
        << "," << r.runs.max_run_frames << "," << FormatDouble(r.fps_hz) << "\n";
    for (const auto& [binning, list] :
         {std::make_pair("rank", &s.rank_bins), std::make_pair("fixed", &s.fixed_bins)}) {
      for (size_t k = 0; k < list->size(); ++k) {
        const ConfidenceBin& b = (*list)[k];
        bins << r.trial << "," << r.detector << "," << r.errors << "," << r.unit << "," << binning
             << "," << k << "," << Num(b.lo, 4) << "," << Num(b.hi, 4) << "," << b.n << ","
             << Num(b.confidence_median, 4) << "," << Num(b.error_median, d) << ","
             << Num(b.error_p75, d) << "," << Num(b.error_p90, d) << ","
             << Num(b.gross_share, 4) << "\n";
      }
    }
  }
  *csv_text = csv.str();
  *bins_text = bins.str();
}

// The Markdown introduction: what each error, unit and statistic means.
void WriteStatsIntro(const DetectorStatsReport& report, std::ostream& md) {
  const DetectorStatsOptions& o = report.options;
  md << "# Detector statistics: " << report.experiment << "\n\n"
     << "Written by `handbench detector-stats` from `" << report.config_path
     << "` (docs/metrics.md \"Detector statistics\"). Errors per detection: `agreement` = "
        "pixel distance to the reprojection of the point that `robust_triangulation` gives "
        "from the other cameras (leave-one-camera-out; reference from detections with "
        "confidence >= "
     << FormatDouble(o.reference_min_confidence) << ", "
     << (o.reference_confidence_weights ? "confidence-weighted" : "unit weights")
     << "); `agreement_debiased` = the same less each (camera, keypoint) track's median "
        "offset over the trial (the frame-to-frame part; a calibration or labelling offset "
        "drops out); `ground_truth` = distance to the projected true point (synthetic data). Unit "
        "`size` = error / the view size (median over frames of the diagonal of the bounding "
        "box of the camera's detections of the hand points, or of all points for sets "
        "without hand). Gross: > "
     << FormatDouble(o.gross_px) << " px, or > " << FormatDouble(o.gross_fraction)
     << " of the view size. Confident: confidence >= " << FormatDouble(o.confident_threshold)
     << ". rho = Spearman(confidence, error); AUROC of confidence for not-gross vs gross "
        "(1 = confidence separates them perfectly, 0.5 = not at all). Runs: consecutive "
        "frames of one (camera, keypoint) with a gross error.\n\n";
}

// The summary table of the pooled rows (pooled) or of the per-trial rows.
void WriteStatsTable(const DetectorStatsReport& report, bool pooled, std::ostream& md) {
  const DetectorStatsOptions& o = report.options;
  md << "| trial | detector | errors | unit | n | rho | AUROC | gross | gross with conf >= "
     << FormatDouble(o.confident_threshold)
     << " | median | p90 | mean run (frames) | mean run (s) | gross in runs >= 2 | >= 5 |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const DetectorStatsRow& r : report.rows) {
    if ((r.trial == "(all)") != pooled) continue;
    const ConfidenceErrorStats& s = r.stats;
    const int d = r.unit == "px" ? 2 : 4;
    md << "| " << r.trial << " | " << r.detector << " | " << r.errors << " | " << r.unit
       << " | " << s.n << " | " << Md(s.spearman, 3) << " | " << Md(s.auroc_gross, 3) << " | "
       << Md(100 * s.gross_share, 1) << "% | " << Md(100 * s.gross_confident_share, 1)
       << "% | " << Md(s.error_median, d) << " | " << Md(s.error_p90, d) << " | "
       << Md(r.runs.mean_run_frames, 2) << " | " << Md(r.runs.mean_run_frames / r.fps_hz, 3)
       << " | " << Md(100 * r.runs.share_in_runs_ge2, 1) << "% | "
       << Md(100 * r.runs.share_in_runs_ge5, 1) << "% |\n";
  }
  md << "\n";
}

// The pooled error quantiles per confidence decile.
void WriteDecileTable(const DetectorStatsReport& report, std::ostream& md) {
  md << "## Error quantiles per confidence decile (pooled)\n\n"
     << "Equal-count bins of the detections sorted by confidence; confidence = the bin's "
        "median; errors in the row's unit.\n\n"
     << "| detector | errors | unit | bin | confidence | n | median | p75 | p90 | gross |\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const DetectorStatsRow& r : report.rows) {
    if (r.trial != "(all)") continue;
    const int d = r.unit == "px" ? 2 : 4;
    for (size_t k = 0; k < r.stats.rank_bins.size(); ++k) {
      const ConfidenceBin& b = r.stats.rank_bins[k];
      md << "| " << r.detector << " | " << r.errors << " | " << r.unit << " | " << k + 1 << " | "
         << Md(b.confidence_median, 3) << " | " << b.n << " | " << Md(b.error_median, d) << " | "
         << Md(b.error_p75, d) << " | " << Md(b.error_p90, d) << " | "
         << Md(100 * b.gross_share, 1) << "% |\n";
    }
  }
}

// The pooled run-length histograms of gross errors and the view sizes.
void WriteRunsAndViewSizes(const DetectorStatsReport& report, std::ostream& md) {
  md << "\n## Run lengths of gross errors (pooled)\n\n"
     << "Runs per length in frames (10 = 10 or more); a frame without an error (no detection "
        "or no reference) ends a run.\n\n"
     << "| detector | errors | unit | gross | runs | 1 | 2 | 3 | 4 | 5 | 6 | 7 | 8 | 9 | >= 10 "
        "| longest (frames) | longest (s) |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
        "---|---|---|---|---|\n";
  for (const DetectorStatsRow& r : report.rows) {
    if (r.trial != "(all)") continue;
    md << "| " << r.detector << " | " << r.errors << " | " << r.unit << " | " << r.runs.gross
       << " | " << r.runs.runs << " |";
    for (int64_t h : r.runs.histogram) md << " " << h << " |";
    md << " " << r.runs.max_run_frames << " | " << Md(r.runs.max_run_frames / r.fps_hz, 3)
       << " |\n";
  }
  md << "\n## View sizes (px)\n\n| trial | detector | camera | size |\n|---|---|---|---|\n";
  for (const auto& v : report.view_sizes)
    for (size_t c = 0; c < v.cameras.size(); ++c)
      md << "| " << v.trial << " | " << v.detector << " | " << v.cameras[c] << " | "
         << Md(v.size_px[c], 1) << " |\n";
}

}  // namespace

std::vector<std::string> WriteDetectorStats(const DetectorStatsReport& report,
                                            const std::string& out_dir) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) HB_THROW(out_dir, ": cannot create output directory: ", ec.message());
  std::string csv, bins;
  StatsCsv(report, &csv, &bins);
  std::ostringstream md;
  WriteStatsIntro(report, md);
  md << "## Pooled over trials\n\n";
  WriteStatsTable(report, true, md);
  md << "## Per trial\n\n";
  WriteStatsTable(report, false, md);
  WriteDecileTable(report, md);
  WriteRunsAndViewSizes(report, md);

  const std::vector<std::string> paths = {out_dir + "/detector_stats.md",
                                          out_dir + "/detector_stats.csv",
                                          out_dir + "/detector_stats_bins.csv"};
  WriteTextFileAtomically(paths[0], md.str());
  WriteTextFileAtomically(paths[1], csv);
  WriteTextFileAtomically(paths[2], bins);
  return paths;
}

void DetectorStatsCommand(const std::string& config, const std::string& out_dir,
                          const DetectorStatsOptions& options, std::ostream& out,
                          std::ostream& log) {
  options.Check();
  const Plugins plugins = MakeBuiltinPlugins();
  const ExperimentSpec spec = LoadExperiment(config, plugins);
  const DetectorStatsReport report = ComputeDetectorStats(spec, plugins, options, log);
  const std::vector<std::string> paths = WriteDetectorStats(report, out_dir);
  out << "| detector | errors | unit | n | rho | AUROC | gross | gross confident | median | "
         "mean run (frames) |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const DetectorStatsRow& r : report.rows) {
    if (r.trial != "(all)") continue;
    const ConfidenceErrorStats& s = r.stats;
    out << "| " << r.detector << " | " << r.errors << " | " << r.unit << " | " << s.n << " | "
        << Md(s.spearman, 3) << " | " << Md(s.auroc_gross, 3) << " | "
        << Md(100 * s.gross_share, 1) << "% | " << Md(100 * s.gross_confident_share, 1)
        << "% | " << Md(s.error_median, r.unit == "px" ? 2 : 4) << " | "
        << Md(r.runs.mean_run_frames, 2) << " |\n";
  }
  for (const std::string& p : paths) log << "wrote " << p << "\n";
}

}  // namespace hb
