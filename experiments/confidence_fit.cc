#include "experiments/confidence_fit.h"

#include <array>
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
#include "core/random.h"
#include "experiments/runner.h"
#include "experiments/synthetic_source.h"
#include "results/plot.h"
#include "synthetic/detector_error.h"

namespace hb {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Num(double x, int decimals) {
  if (!std::isfinite(x)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, x);
  return buf;
}

std::string JoinNumbers(const std::vector<double>& v) {
  std::string out;
  for (size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + FormatDouble(v[i]);
  return out;
}

// The tasks of `detector` (one per trial) in task order; "" = the first detector.
std::vector<const TaskSpec*> DetectorTasks(const ExpandedExperiment& expanded,
                                           const ExperimentSpec& spec, std::string* detector,
                                           const char* which) {
  if (!spec.sweep.empty())
    HB_THROW(spec.file, ": the ", which, " experiment has a sweep; confidence-fit needs one "
             "without (a sweep point's detector is a different detector)");
  if (detector->empty()) *detector = spec.detectors.front().name;
  std::vector<std::string> names;
  for (const PluginEntry& d : spec.detectors) names.push_back(d.name);
  if (std::find(names.begin(), names.end(), *detector) == names.end())
    HB_THROW(spec.file, ": ", UnknownNameMessage(std::string(which) + " detector", *detector, names));
  std::vector<const TaskSpec*> out;
  std::set<std::string> seen;
  for (const TaskSpec& t : expanded.tasks)
    if (t.detector->name == *detector && seen.insert(t.trial_id).second) out.push_back(&t);
  return out;
}

bool SamePixels(const Observations2D& a, const Observations2D& b) {
  if (a.data().size() != b.data().size()) return false;
  for (size_t i = 0; i < a.data().size(); ++i) {
    const Detection2D &p = a.data()[i], &q = b.data()[i];
    if (p.IsMissing() != q.IsMissing()) return false;
    if (!p.IsMissing() && (p.u != q.u || p.v != q.v)) return false;
  }
  return true;
}

}  // namespace

void ConfidenceFitOptions::Check() const {
  const std::pair<const char*, const std::vector<double>*> lists[] = {
      {"--offsets", &offsets}, {"--slopes", &slopes}, {"--noises", &noises}, {"--drops", &drops}};
  for (const auto& [name, list] : lists) {
    if (list->empty()) HB_THROW(name, ": needs at least one value");
    for (double v : *list)
      if (!std::isfinite(v)) HB_THROW(name, ": ", v, " is not a finite number");
  }
  for (double v : slopes)
    if (!(v > 0)) HB_THROW("--slopes: ", FormatDouble(v), " must be > 0 (confidence_slope)");
  for (double v : noises)
    if (v < 0) HB_THROW("--noises: ", FormatDouble(v), " must be >= 0 (confidence_noise)");
  for (double v : drops)
    if (v < 0) HB_THROW("--drops: ", FormatDouble(v), " must be >= 0 (occluded_logit_drop)");
  if (errors != "agreement" && errors != "agreement_debiased")
    HB_THROW("--errors '", errors, "': must be agreement or agreement_debiased");
  if (!(gross_fraction > 0)) HB_THROW("--gross-fraction ", FormatDouble(gross_fraction), ": must be > 0");
}

ConfidenceCurve MakeConfidenceCurve(const std::vector<double>& confidence,
                                    const std::vector<double>& error, double gross_fraction) {
  ConfidenceErrorOptions o;
  o.gross_threshold = gross_fraction;
  ConfidenceCurve c;
  c.stats = ConfidenceErrorStatistics(confidence, error, o);
  for (const ConfidenceBin& b : c.stats.rank_bins) {
    c.relative_median.push_back(b.error_median / c.stats.error_median);
    c.relative_p90.push_back(b.error_p90 / c.stats.error_median);
  }
  return c;
}

FitResidual ConfidenceFitResidual(const ConfidenceCurve& s, const ConfidenceCurve& r) {
  FitResidual f;
  if (s.stats.status != MetricStatus::kOk || r.stats.status != MetricStatus::kOk ||
      s.relative_median.size() != r.relative_median.size()) {
    f.total = f.bins = f.spearman = f.deciles = kNaN;
    return f;
  }
  double sum = 0;
  int n = 0;
  for (size_t k = 0; k < s.relative_median.size(); ++k) {
    for (const auto& [a, b] : {std::make_pair(s.relative_median[k], r.relative_median[k]),
                               std::make_pair(s.relative_p90[k], r.relative_p90[k])}) {
      const double d = std::log(a) - std::log(b);
      // A bin whose quantile is 0 or undefined scores as a factor of e off.
      sum += std::isfinite(d) ? d * d : 1.0;
      ++n;
    }
  }
  f.bins = sum / n;
  const double dr = s.stats.spearman - r.stats.spearman;
  f.spearman = std::isfinite(dr) ? dr * dr : 1.0;
  double dc = 0;
  for (size_t k = 0; k < s.stats.confidence_deciles.size(); ++k) {
    const double d = s.stats.confidence_deciles[k] - r.stats.confidence_deciles[k];
    dc += d * d;
  }
  f.deciles = dc / s.stats.confidence_deciles.size();
  f.total = f.bins + f.spearman + f.deciles;
  return f;
}

namespace {

// Which errors the fit matches: TrialDetectorErrors::agreement_norm or debiased_norm.
using FittedErrors = DetectionErrors TrialDetectorErrors::*;

// What both sides of the fit share.
struct FitContext {
  const Plugins& plugins;
  const TrialSource& trials;
  const DetectorStatsOptions& ds;  // unit-weight reference from every detection
  FittedErrors fitted_errors;
  const ConfidenceFitOptions& options;
  std::ostream& log;
};

// The real side: the confidence-error curve of the real detector's detections.
void FitRealSide(const FitContext& ctx, ConfidenceFitResult* result) {
  const ExperimentSpec real = LoadExperiment(result->real_config, ctx.plugins);
  const ExpandedExperiment real_tasks = ExpandTasks(real, ctx.plugins);
  result->real_detector = ctx.options.real_detector;
  std::vector<double> real_conf, real_err;
  for (const TaskSpec* t : DetectorTasks(real_tasks, real, &result->real_detector, "real")) {
    const ExperimentSpec& point = real_tasks.points[t->sweep_point];
    const Trial trial = ctx.trials(point, *t);
    const TrialDetectorErrors e = ComputeTrialDetectorErrors(
        trial, DetectOnTrial(point, *t, trial, ctx.plugins), point.data.fps_hz, ctx.ds);
    real_conf.insert(real_conf.end(), e.confidence.begin(), e.confidence.end());
    const DetectionErrors& v = e.*ctx.fitted_errors;
    real_err.insert(real_err.end(), v.values.begin(), v.values.end());
    ++result->real_trials;
    ctx.log << "confidence-fit: real " << t->trial_id << " " << result->real_detector << "\n";
  }
  result->real = MakeConfidenceCurve(real_conf, real_err, ctx.options.gross_fraction);
  if (result->real.stats.status != MetricStatus::kOk)
    HB_THROW(result->real_config, ": detector '", result->real_detector,
             "' has no detection with an agreement error (no camera has 2 others seeing it)");
}

// One synthetic trial: the detector's input and the agreement errors of its
// detections (recomputed when the pixels move).
struct SynTrial {
  Trial trial;
  DetectorInput input;
  TrialDetectorErrors errors;
};

// The synthetic side's trials, inputs and agreement errors, once; *base gets
// the configured synthetic_error options (result->configured their
// confidence parameters). Checks that DetectWithDetails with them reproduces
// the run's detections.
std::vector<std::unique_ptr<SynTrial>> LoadSyntheticTrials(const FitContext& ctx,
                                                           SyntheticErrorOptions* base,
                                                           ConfidenceFitResult* result) {
  const std::string& synthetic_config = result->synthetic_config;
  const ExperimentSpec syn = LoadExperiment(synthetic_config, ctx.plugins);
  const ExpandedExperiment syn_tasks = ExpandTasks(syn, ctx.plugins);
  result->synthetic_detector = ctx.options.synthetic_detector;
  const std::vector<const TaskSpec*> tasks =
      DetectorTasks(syn_tasks, syn, &result->synthetic_detector, "synthetic");
  if (tasks.front()->detector->plugin != "synthetic_error")
    HB_THROW(synthetic_config, ": detector '", result->synthetic_detector, "' is a '",
             tasks.front()->detector->plugin,
             "' detector; confidence-fit varies the parameters of a synthetic_error detector");
  *base = SyntheticErrorOptionsFromConfig(tasks.front()->detector->options);
  result->configured = {base->confidence_offset, base->confidence_slope, base->confidence_noise,
                        base->occluded_logit_drop};
  std::vector<std::unique_ptr<SynTrial>> syn_trials;
  for (const TaskSpec* t : tasks) {
    const ExperimentSpec& point = syn_tasks.points[t->sweep_point];
    auto s = std::make_unique<SynTrial>();
    s->trial = ctx.trials(point, *t);
    if (!s->trial.ground_truth) HB_THROW(synthetic_config, ": trial ", t->trial_id, " has no ground truth");
    // The input DetectOnTrial gives the detector (runner.cc), so that the
    // configured point reproduces `handbench run`'s detections.
    s->input.rig = &s->trial.rig;
    s->input.keypoints = &s->trial.keypoints;
    s->input.ground_truth = &*s->trial.ground_truth;
    s->input.num_frames = s->trial.ground_truth->keypoints_in_world.num_frames();
    s->input.fps_hz = point.data.fps_hz;
    s->input.seed = t->detection_seed;
    const Observations2D run_obs = DetectOnTrial(point, *t, s->trial, ctx.plugins);
    const SyntheticDetections d = SyntheticErrorDetector(*base).DetectWithDetails(s->input);
    if (!SamePixels(run_obs, d.observations) || Confidences(run_obs) != Confidences(d.observations))
      HB_THROW("confidence-fit: detector '", result->synthetic_detector, "' on trial ", t->trial_id,
               ": DetectWithDetails with the configured options does not reproduce the run's "
               "detections (the fit's inputs differ from DetectOnTrial's)");
    s->errors = ComputeTrialDetectorErrors(s->trial, d.observations, point.data.fps_hz, ctx.ds);
    ctx.log << "confidence-fit: synthetic " << t->trial_id << " " << result->synthetic_detector
            << "\n";
    syn_trials.push_back(std::move(s));
  }
  return syn_trials;
}

// The synthetic curves at one point of the grid.
struct Evaluated {
  ConfidenceCurve agreement, ground_truth;
};

// Confidences (and, if the pixels moved, fresh errors) at one point.
Evaluated EvaluateSynthetic(const FitContext& ctx, const SyntheticErrorOptions& base,
                            std::vector<std::unique_ptr<SynTrial>>& syn_trials,
                            const ConfidenceParams& p, bool with_ground_truth) {
  SyntheticErrorOptions o = base;
  o.confidence_offset = p.offset;
  o.confidence_slope = p.slope;
  o.confidence_noise = p.noise;
  o.occluded_logit_drop = p.drop;
  o.Check();
  const SyntheticErrorDetector detector(o);
  std::vector<double> conf, err, gt_err;
  for (auto& s : syn_trials) {
    const SyntheticDetections d = detector.DetectWithDetails(s->input);
    if (!SamePixels(d.observations, s->errors.observations)) {
      ctx.log << "confidence-fit: the detector's pixels depend on its confidence parameters; "
                 "recomputing the agreement errors\n";
      s->errors = ComputeTrialDetectorErrors(s->trial, d.observations, s->input.fps_hz, ctx.ds);
    }
    const std::vector<double> c = Confidences(d.observations);
    conf.insert(conf.end(), c.begin(), c.end());
    const DetectionErrors& v = s->errors.*ctx.fitted_errors;
    err.insert(err.end(), v.values.begin(), v.values.end());
    if (with_ground_truth)
      gt_err.insert(gt_err.end(), s->errors.ground_truth_norm.values.begin(),
                    s->errors.ground_truth_norm.values.end());
  }
  Evaluated e;
  e.agreement = MakeConfidenceCurve(conf, err, ctx.options.gross_fraction);
  if (with_ground_truth)
    e.ground_truth = MakeConfidenceCurve(conf, gt_err, ctx.options.gross_fraction);
  return e;
}

// Every point of the grid, in grid order, into result->grid; result->best the lowest J.
template <typename Evaluate>
void SearchGrid(const FitContext& ctx, const Evaluate& evaluate, ConfidenceFitResult* result) {
  const ConfidenceFitOptions& options = ctx.options;
  const size_t total = options.offsets.size() * options.slopes.size() * options.noises.size() *
                       options.drops.size();
  ctx.log << "confidence-fit: " << total << " grid points\n";
  double best = std::numeric_limits<double>::infinity();
  for (double a : options.offsets)
    for (double b : options.slopes)
      for (double n : options.noises)
        for (double d : options.drops) {
          ConfidenceFitPoint p;
          p.params = {a, b, n, d};
          const Evaluated e = evaluate(p.params, false);
          p.residual = ConfidenceFitResidual(e.agreement, result->real);
          p.spearman = e.agreement.stats.spearman;
          p.auroc = e.agreement.stats.auroc_gross;
          p.gross_confident_share = e.agreement.stats.gross_confident_share;
          if (p.residual.total < best) {
            best = p.residual.total;
            result->best = result->grid.size();
          }
          result->grid.push_back(p);
          if (result->grid.size() % 100 == 0 || result->grid.size() == total)
            ctx.log << "confidence-fit: " << result->grid.size() << " of " << total << "\n";
        }
}

}  // namespace

ConfidenceFitResult RunConfidenceFit(const std::string& real_config,
                                     const std::string& synthetic_config,
                                     const ConfidenceFitOptions& options, std::ostream& log) {
  options.Check();
  const Plugins plugins = MakeBuiltinPlugins();
  DetectorStatsOptions ds;  // unit-weight reference from every detection
  ds.gross_fraction = options.gross_fraction;
  ConfidenceFitResult result;
  result.real_config = real_config;
  result.synthetic_config = synthetic_config;
  const TrialSource trials = MakeTrialSource();
  const FitContext ctx{plugins, trials, ds,
                       options.errors == "agreement" ? &TrialDetectorErrors::agreement_norm
                                                     : &TrialDetectorErrors::debiased_norm,
                       options, log};
  FitRealSide(ctx, &result);
  SyntheticErrorOptions base;
  std::vector<std::unique_ptr<SynTrial>> syn_trials = LoadSyntheticTrials(ctx, &base, &result);
  result.synthetic_trials = static_cast<int>(syn_trials.size());
  auto evaluate = [&](const ConfidenceParams& p, bool with_ground_truth) {
    return EvaluateSynthetic(ctx, base, syn_trials, p, with_ground_truth);
  };

  const Evaluated configured = evaluate(result.configured, true);
  result.configured_curve = configured.agreement;
  result.configured_ground_truth_curve = configured.ground_truth;
  result.configured_residual = ConfidenceFitResidual(configured.agreement, result.real);
  SearchGrid(ctx, evaluate, &result);
  const Evaluated fitted = evaluate(result.grid[result.best].params, true);
  result.best_curve = fitted.agreement;
  result.best_ground_truth_curve = fitted.ground_truth;
  return result;
}

namespace {

std::string ParamsText(const ConfidenceParams& p) {
  return StrCat("confidence_offset ", FormatDouble(p.offset), ", confidence_slope ",
                FormatDouble(p.slope), ", confidence_noise ", FormatDouble(p.noise),
                ", occluded_logit_drop ", FormatDouble(p.drop));
}

std::string ResidualText(const FitResidual& f) {
  return StrCat("J = ", Num(f.total, 4), " (bins ", Num(f.bins, 4), ", Spearman ",
                Num(f.spearman, 4), ", confidence deciles ", Num(f.deciles, 4), ")");
}

// confidence_fit_grid.csv: one row per grid point.
std::string GridCsv(const ConfidenceFitResult& r) {
  std::ostringstream grid;
  grid << "confidence_offset,confidence_slope,confidence_noise,occluded_logit_drop,J,J_bins,"
          "J_spearman,J_deciles,spearman,auroc_gross,gross_confident_share\n";
  for (const ConfidenceFitPoint& p : r.grid)
    grid << FormatDouble(p.params.offset) << "," << FormatDouble(p.params.slope) << ","
         << FormatDouble(p.params.noise) << "," << FormatDouble(p.params.drop) << ","
         << Num(p.residual.total, 6) << "," << Num(p.residual.bins, 6) << ","
         << Num(p.residual.spearman, 6) << "," << Num(p.residual.deciles, 6) << ","
         << Num(p.spearman, 4) << "," << Num(p.auroc, 4) << "," << Num(p.gross_confident_share, 4)
         << "\n";
  return grid.str();
}

// The curves written: real, synthetic configured and fitted (the three
// compared in the table and figure), then the synthetic ones against ground truth.
struct Side {
  const char* name;
  const ConfidenceCurve* curve;
};
using Sides = std::array<Side, 5>;

Sides CurveSides(const ConfidenceFitResult& r) {
  return {{{"real", &r.real},
           {"synthetic_configured", &r.configured_curve},
           {"synthetic_fitted", &r.best_curve},
           {"synthetic_configured_ground_truth", &r.configured_ground_truth_curve},
           {"synthetic_fitted_ground_truth", &r.best_ground_truth_curve}}};
}

// confidence_fit_curves.csv: one row per side and confidence bin.
std::string CurvesCsv(const Sides& sides) {
  std::ostringstream curves;
  curves << "side,bin,n,confidence_median,median,p90,relative_median,relative_p90\n";
  for (const Side& s : sides)
    for (size_t k = 0; k < s.curve->stats.rank_bins.size(); ++k) {
      const ConfidenceBin& b = s.curve->stats.rank_bins[k];
      curves << s.name << "," << k + 1 << "," << b.n << "," << Num(b.confidence_median, 4) << ","
             << Num(b.error_median, 5) << "," << Num(b.error_p90, 5) << ","
             << Num(s.curve->relative_median[k], 4) << "," << Num(s.curve->relative_p90[k], 4)
             << "\n";
    }
  return curves.str();
}

// confidence_fit.md: what was fitted, the configured and fitted points, the
// summary table and the per-decile table.
std::string SummaryMarkdown(const ConfidenceFitResult& r, const ConfidenceFitOptions& options,
                            const Sides& sides) {
  const ConfidenceFitPoint& best = r.grid[r.best];
  std::ostringstream md;
  md << "# Confidence fit\n\nWritten by `handbench confidence-fit " << r.real_config << " "
     << r.synthetic_config << "` (docs/synthetic.md \"Confidence measured on real "
     << "detections\"). Real: detector `" << r.real_detector << "`, " << r.real_trials
     << " trial(s); synthetic: detector `" << r.synthetic_detector << "`, " << r.synthetic_trials
     << " trial(s). Errors: leave-one-camera-out agreement errors (robust_triangulation of the "
        "other cameras, unit weights)"
     << (options.errors == "agreement" ? "" : " less each track's median offset")
     << " / the view size.\n\n"
     << "Grid: confidence_offset {" << JoinNumbers(options.offsets) << "}, confidence_slope {"
     << JoinNumbers(options.slopes) << "}, confidence_noise {" << JoinNumbers(options.noises)
     << "}, occluded_logit_drop {" << JoinNumbers(options.drops) << "}: " << r.grid.size()
     << " points.\n\n"
     << "- configured (old defaults): " << ParamsText(r.configured) << ": "
     << ResidualText(r.configured_residual) << "\n"
     << "- fitted: " << ParamsText(best.params) << ": " << ResidualText(best.residual) << "\n\n"
     << "| | rho | AUROC (gross > " << FormatDouble(options.gross_fraction)
     << " of size) | gross with conf >= 0.5 | median error (of size) | confidence deciles 10/50/90% |\n"
     << "|---|---|---|---|---|---|\n";
  for (const Side& s : sides) {
    const ConfidenceErrorStats& st = s.curve->stats;
    md << "| " << s.name << " | " << Num(st.spearman, 3) << " | " << Num(st.auroc_gross, 3)
       << " | " << Num(100 * st.gross_confident_share, 1) << "% | " << Num(st.error_median, 4)
       << " | " << Num(st.confidence_deciles[0], 3) << " / " << Num(st.confidence_deciles[4], 3)
       << " / " << Num(st.confidence_deciles[8], 3) << " |\n";
  }
  md << "\nPer confidence decile (confidence = the bin's median; errors as a fraction of the view "
        "size):\n\n| bin |";
  for (int s = 0; s < 3; ++s) md << " " << sides[s].name << ": conf / median / p90 |";
  md << "\n|---|---|---|---|\n";
  for (size_t k = 0; k < r.real.stats.rank_bins.size(); ++k) {
    md << "| " << k + 1 << " |";
    for (int s = 0; s < 3; ++s) {
      const ConfidenceBin& b = sides[s].curve->stats.rank_bins[k];
      md << " " << Num(b.confidence_median, 3) << " / " << Num(b.error_median, 4) << " / "
         << Num(b.error_p90, 4) << " |";
    }
    md << "\n";
  }
  return md.str();
}

// The figure: median and p90 per decile, absolute and relative to the median.
Figure ConfidenceFigure(const ConfidenceFitResult& r, const Sides& sides) {
  const ConfidenceFitPoint& best = r.grid[r.best];
  Figure fig;
  fig.width_px = 1100;
  fig.height_px = 520;
  fig.columns = 2;
  fig.title = "Normalised agreement error per confidence decile: real " + r.real_detector +
              " vs synthetic " + r.synthetic_detector;
  Panel abs, rel;
  abs.title = "error / view size (solid: median, dashed: 90th percentile)";
  abs.x_axis = {"confidence (bin median)", 0.0, 1.0, std::nullopt};
  abs.y_axis = {"agreement error (% of view size)", 0.0, std::nullopt, std::nullopt};
  rel.title = "relative to each side's overall median (what the fit matches)";
  rel.x_axis = {"confidence (bin median)", 0.0, 1.0, std::nullopt};
  rel.y_axis = {"error / overall median", 0.0, std::nullopt, std::nullopt};
  const std::string labels[3] = {
      "real (" + r.real_detector + ")", "synthetic, old defaults",
      "synthetic, fitted"};
  const Color colors[3] = {{0, 0, 0}, PaletteColor(0), PaletteColor(2)};
  for (int s = 0; s < 3; ++s) {
    const ConfidenceCurve& c = *sides[s].curve;
    for (int q = 0; q < 2; ++q) {
      Series a, b;
      a.label = q == 0 ? labels[s] : "";
      b.label = a.label;
      a.color = b.color = colors[s];
      a.dashed = b.dashed = q == 1;
      a.markers = b.markers = true;
      for (size_t k = 0; k < c.stats.rank_bins.size(); ++k) {
        const ConfidenceBin& bin = c.stats.rank_bins[k];
        a.x.push_back(bin.confidence_median);
        a.y.push_back(100 * (q == 0 ? bin.error_median : bin.error_p90));
        b.x.push_back(bin.confidence_median);
        b.y.push_back(q == 0 ? c.relative_median[k] : c.relative_p90[k]);
      }
      abs.series.push_back(a);
      rel.series.push_back(b);
    }
  }
  abs.note = StrCat("real: ", r.real_trials, " trial(s), n = ", r.real.stats.n,
                    "; synthetic: ", r.synthetic_trials, " trial(s), n = ", r.best_curve.stats.n,
                    "; fitted: ", ParamsText(best.params));
  rel.note =
      ResidualText(best.residual) + " fitted; " + ResidualText(r.configured_residual) + " old";
  fig.panels = {abs, rel};
  return fig;
}

}  // namespace

std::vector<std::string> WriteConfidenceFit(const ConfidenceFitResult& r,
                                            const ConfidenceFitOptions& options,
                                            const std::string& out_dir) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) HB_THROW(out_dir, ": cannot create output directory: ", ec.message());
  const Sides sides = CurveSides(r);
  const std::string grid = GridCsv(r);
  const std::string curves = CurvesCsv(sides);
  const std::string md = SummaryMarkdown(r, options, sides);
  const Figure fig = ConfidenceFigure(r, sides);
  const std::string stem =
      options.figure_stem.empty() ? out_dir + "/confidence_vs_error" : options.figure_stem;
  if (!fs::path(stem).parent_path().empty()) fs::create_directories(fs::path(stem).parent_path(), ec);
  std::vector<std::string> paths = WriteFigure(fig, stem);

  const std::vector<std::string> texts = {out_dir + "/confidence_fit.md",
                                          out_dir + "/confidence_fit_grid.csv",
                                          out_dir + "/confidence_fit_curves.csv"};
  WriteTextFileAtomically(texts[0], md);
  WriteTextFileAtomically(texts[1], grid);
  WriteTextFileAtomically(texts[2], curves);
  paths.insert(paths.begin(), texts.begin(), texts.end());
  return paths;
}

}  // namespace hb
