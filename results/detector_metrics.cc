#include "results/detector_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "core/error.h"
#include "core/options.h"

namespace hb {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Px(double d) { return FormatDouble(d) + "px"; }

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The pixel of p in `camera` when p is finite, in front and projects onto the
// imager; NaN otherwise.
bool ReferencePixel(const Camera& camera, const Eigen::Vector3d& p, Eigen::Vector2d* q) {
  if (!p.allFinite() || !camera.InFront(p)) return false;
  *q = camera.Project(p);
  return q->allFinite() && camera.InImage(*q);
}

// Summary of the detections i with select(i).
template <typename Select>
DetectionSummary Summarise(const DetectorMetricsInput& in, const DetectorMetricsOptions& options,
                           const Select& select) {
  DetectionSummary s;
  std::vector<double> errors;
  for (size_t i = 0; i < in.size(); ++i) {
    if (!select(i)) continue;
    ++s.candidates;
    if (!in.has_reference[i]) continue;
    ++s.with_reference;
    if (std::isfinite(in.error_px[i])) errors.push_back(in.error_px[i]);
  }
  s.detected = static_cast<int64_t>(errors.size());
  // Sorted: PCK, AUC and the mean are then sums in a fixed order, whatever
  // order the selection visited (and the median reads off the same vector).
  std::sort(errors.begin(), errors.end());
  if (s.with_reference > 0) {
    s.has_pck = true;
    const double n = static_cast<double>(s.with_reference);
    s.detected_share = static_cast<double>(s.detected) / n;
    for (double d : options.pck_thresholds_px) s.pck.push_back(PckAt(errors, s.with_reference, d));
    double area = 0;
    for (double e : errors) area += std::max(0.0, 1 - e / options.auc_max_px);
    s.auc = area / n;
  }
  if (s.detected > 0) {
    s.has_epe = true;
    double sum = 0;
    for (double e : errors) sum += e;
    s.epe_mean_px = sum / static_cast<double>(s.detected);
    s.epe_median_px = QuantileOfSorted(errors, 0.5);
  }
  return s;
}

void CheckInput(const DetectorMetricsInput& in, const KeypointSet& keypoints) {
  const size_t n = in.size();
  if (in.num_frames < 0 || in.num_cameras < 0 || in.num_keypoints < 0)
    HB_THROW("ComputeDetectorMetrics: negative size ", in.num_frames, " x ", in.num_cameras, " x ",
             in.num_keypoints);
  if (in.has_reference.size() != n || in.error_px.size() != n || in.confidence.size() != n)
    HB_THROW("ComputeDetectorMetrics: ", in.has_reference.size(), " reference flags, ",
             in.error_px.size(), " errors and ", in.confidence.size(), " confidences for ",
             in.num_frames, " frames x ", in.num_cameras, " cameras x ", in.num_keypoints,
             " keypoints (", n, " each)");
  if (!in.occluded.empty() && in.occluded.size() != n)
    HB_THROW("ComputeDetectorMetrics: ", in.occluded.size(), " occlusion flags for ", n,
             " detections (need 0 or ", n, ")");
  if (keypoints.size() != in.num_keypoints)
    HB_THROW("ComputeDetectorMetrics: keypoint set '", keypoints.name(), "' has ", keypoints.size(),
             " keypoints, the detections ", in.num_keypoints);
}

// One selection's entries: the quantity names with `group` ("" or "_hand")
// before the unit.
void AppendSummary(const std::string& p, const std::string& group, const DetectionSummary& s,
                   const DetectorMetricsOptions& o,
                   std::vector<std::pair<std::string, double>>* m) {
  if (s.has_epe) {
    m->emplace_back(p + "epe" + group + "_px", s.epe_mean_px);
    m->emplace_back(p + "epe_median" + group + "_px", s.epe_median_px);
  }
  if (s.has_pck) {
    for (size_t k = 0; k < s.pck.size(); ++k)
      m->emplace_back(p + "pck" + group + "_" + Px(o.pck_thresholds_px[k]), s.pck[k]);
    m->emplace_back(p + "auc" + group + "_" + Px(o.auc_max_px), s.auc);
    m->emplace_back(p + "detected_share" + group, s.detected_share);
  }
}

std::string SummaryNote(const std::string& p, const std::string& group, const DetectionSummary& s) {
  std::string text = StrCat(p, "metrics", group, ": ", s.CountsText());
  if (!s.has_pck)
    text += "; no keypoint with a reference: no PCK, AUC or detected share";
  else if (!s.has_epe)
    text += "; nothing detected: no EPE";
  return text;
}

}  // namespace

const char* DetectorReferenceName(DetectorReference reference) {
  switch (reference) {
    case DetectorReference::kGroundTruth:
      return "ground_truth";
    case DetectorReference::kAgreement:
      return "agreement";
  }
  return "?";
}

const char* DetectorMetricPrefix(DetectorReference reference) {
  return reference == DetectorReference::kGroundTruth ? "det_" : "det_agree_";
}

void DetectorMetricsOptions::Check() const {
  for (size_t k = 0; k < pck_thresholds_px.size(); ++k) {
    const double d = pck_thresholds_px[k];
    if (!(std::isfinite(d) && d > 0))
      HB_THROW("DetectorMetricsOptions::pck_thresholds_px[", k, "] = ", FormatDouble(d),
               ". Violated constraint: finite and > 0");
    if (k > 0 && !(d > pck_thresholds_px[k - 1]))
      HB_THROW("DetectorMetricsOptions::pck_thresholds_px[", k, "] = ", FormatDouble(d),
               " <= the threshold before it (", FormatDouble(pck_thresholds_px[k - 1]),
               "). Violated constraint: strictly increasing");
  }
  if (!(std::isfinite(auc_max_px) && auc_max_px > 0))
    HB_THROW("DetectorMetricsOptions::auc_max_px = ", FormatDouble(auc_max_px),
             ". Violated constraint: finite and > 0");
  if (!(std::isfinite(gross_px) && gross_px > 0))
    HB_THROW("DetectorMetricsOptions::gross_px = ", FormatDouble(gross_px),
             ". Violated constraint: finite and > 0");
  if (confidence_bins < 1)
    HB_THROW("DetectorMetricsOptions::confidence_bins = ", confidence_bins,
             ". Violated constraint: confidence_bins >= 1");
}

namespace {

// The metrics input from per-detection errors against a reference: sizes,
// errors and confidences copied, the occlusion flags checked ([T][C][J] or
// none; `what` names the caller and the flags' source in the message), and
// has_reference(t, c, j, i) deciding for each detection whether it has a
// reference (an error without one is set NaN).
template <typename HasReference>
DetectorMetricsInput InputFromErrors(DetectorReference reference, const DetectionErrors& errors,
                                     const Observations2D& observations,
                                     const std::vector<uint8_t>& occluded, const std::string& what,
                                     const HasReference& has_reference) {
  DetectorMetricsInput in;
  in.reference = reference;
  in.num_frames = errors.num_frames;
  in.num_cameras = errors.num_cameras;
  in.num_keypoints = errors.num_keypoints;
  in.has_reference.assign(in.size(), 0);
  in.error_px = errors.values;
  in.confidence = Confidences(observations);
  if (!occluded.empty()) {
    if (occluded.size() != in.size())
      HB_THROW(what, " ", occluded.size(), " occlusion flags for ", in.num_frames, " frames x ",
               in.num_cameras, " cameras x ", in.num_keypoints, " keypoints (need 0 or ", in.size(), ")");
    in.occluded = occluded;
  }
  for (int t = 0; t < in.num_frames; ++t)
    for (int c = 0; c < in.num_cameras; ++c)
      for (int j = 0; j < in.num_keypoints; ++j) {
        const size_t i = errors.Index(t, c, j);
        if (has_reference(t, c, j, i)) {
          in.has_reference[i] = 1;
        } else {
          in.error_px[i] = kNaN;  // a reference off the imager (or none) is no reference
        }
      }
  return in;
}

}  // namespace

DetectorMetricsInput GroundTruthMetricsInput(const Rig& rig, const Observations2D& observations,
                                             const GroundTruth& truth) {
  const DetectionErrors errors = GroundTruthErrors(rig, observations, truth.keypoints_in_world);
  return InputFromErrors(DetectorReference::kGroundTruth, errors, observations, truth.occluded,
                         "GroundTruthMetricsInput: the ground truth has",
                         [&](int t, int c, int j, size_t) {
                           Eigen::Vector2d q;
                           return ReferencePixel(rig[c], truth.keypoints_in_world.at(t, j), &q);
                         });
}

DetectorMetricsInput AgreementMetricsInput(const Rig& rig, const Observations2D& observations,
                                           const TriangulateFn& triangulate,
                                           const AgreementOptions& options,
                                           const std::vector<uint8_t>& occluded) {
  std::vector<double> reference_px;
  const DetectionErrors errors =
      AgreementErrors(rig, observations, triangulate, options, &reference_px);
  return InputFromErrors(DetectorReference::kAgreement, errors, observations, occluded,
                         "AgreementMetricsInput: given", [&](int, int c, int, size_t i) {
                           const Eigen::Vector2d q(reference_px[2 * i], reference_px[2 * i + 1]);
                           return q.allFinite() && rig[c].InImage(q);
                         });
}

std::vector<KeypointGroup> DetectorKeypointGroups(const KeypointSet& keypoints) {
  std::vector<KeypointGroup> out;
  std::vector<int> hand = keypoints.hand_indices();
  if (hand.empty())
    for (int j = 0; j < keypoints.size(); ++j) hand.push_back(j);
  std::sort(hand.begin(), hand.end());
  const std::set<int> hand_set(hand.begin(), hand.end());
  KeypointGroup arm{"arm", {}};
  for (int j = 0; j < keypoints.size(); ++j)
    if (!hand_set.count(j)) arm.indices.push_back(j);
  // The hand_21 names of the whole-body built-ins' hand points.
  std::map<std::string, std::string> alias;
  for (const std::string& builtin : {std::string("coco_wholebody_133"), std::string("halpe_136")})
    if (keypoints == KeypointSet::Builtin(builtin))
      for (const char* side : {"left", "right"})
        for (const auto& [name, hand_name] : KeypointSet::HandAliases(builtin, side))
          alias[name] = hand_name;
  KeypointGroup tips{"fingertips", {}};
  for (int j : hand) {
    const std::string& name = keypoints.Name(j);
    const auto it = alias.find(name);
    if (EndsWith(name, "_tip") || (it != alias.end() && EndsWith(it->second, "_tip")))
      tips.indices.push_back(j);
  }
  out.push_back({"hand", hand});
  if (!arm.indices.empty()) out.push_back(std::move(arm));
  if (!tips.indices.empty()) out.push_back(std::move(tips));
  return out;
}

std::string DetectionSummary::CountsText() const {
  return StrCat(with_reference, " keypoints with a reference of ", candidates, ", ", detected,
                " detected");
}

double PckAt(const std::vector<double>& sorted_errors_px, int64_t with_reference, double d_px) {
  if (with_reference <= 0) return kNaN;
  // e < d: the errors before the first one >= d.
  const auto within = std::lower_bound(sorted_errors_px.begin(), sorted_errors_px.end(), d_px) -
                      sorted_errors_px.begin();
  return static_cast<double>(within) / static_cast<double>(with_reference);
}

DetectorMetricsResult ComputeDetectorMetrics(const DetectorMetricsInput& input,
                                             const KeypointSet& keypoints,
                                             const DetectorMetricsOptions& options) {
  options.Check();
  CheckInput(input, keypoints);
  DetectorMetricsResult r;
  r.reference = input.reference;
  r.options = options;
  const size_t J = static_cast<size_t>(input.num_keypoints);
  r.all = Summarise(input, options, [](size_t) { return true; });
  for (const KeypointGroup& g : DetectorKeypointGroups(keypoints)) {
    std::vector<uint8_t> in_group(J, 0);
    for (int j : g.indices) in_group[j] = 1;
    r.groups.emplace_back(
        g.name, Summarise(input, options, [&](size_t i) { return in_group[i % J] != 0; }));
  }
  if (!input.occluded.empty()) {
    r.groups.emplace_back(
        "visible", Summarise(input, options, [&](size_t i) { return input.occluded[i] == 0; }));
    r.groups.emplace_back(
        "occluded", Summarise(input, options, [&](size_t i) { return input.occluded[i] != 0; }));
  }
  // Calibration over the detections with a reference (the others have a NaN
  // error and are excluded by ConfidenceErrorStatistics).
  ConfidenceErrorOptions co;
  co.gross_threshold = options.gross_px;
  co.num_rank_bins = options.confidence_bins;
  r.calibration = ConfidenceErrorStatistics(input.confidence, input.error_px, co);
  return r;
}

void AppendDetectorMetrics(const DetectorMetricsResult& result,
                           std::vector<std::pair<std::string, double>>* metrics,
                           std::vector<std::string>* notes) {
  const std::string p = DetectorMetricPrefix(result.reference);
  const DetectorMetricsOptions& o = result.options;
  AppendSummary(p, "", result.all, o, metrics);
  notes->push_back(SummaryNote(p, "", result.all) +
                   " (reference: " + DetectorReferenceName(result.reference) + ")");
  for (const auto& [name, s] : result.groups) {
    AppendSummary(p, "_" + name, s, o, metrics);
    notes->push_back(SummaryNote(p, "_" + name, s));
  }
  const ConfidenceErrorStats& c = result.calibration;
  std::vector<std::string> absent;
  if (std::isfinite(c.auroc_gross)) {
    metrics->emplace_back(p + "auroc_gross_" + Px(o.gross_px), c.auroc_gross);
  } else {
    absent.push_back(StrCat("auroc_gross_", Px(o.gross_px), " (", c.gross, " of ", c.n,
                            " errors > ", FormatDouble(o.gross_px), " px: needs both classes)"));
  }
  if (std::isfinite(c.spearman)) {
    metrics->emplace_back(p + "conf_spearman", c.spearman);
  } else {
    absent.push_back("conf_spearman (fewer than 2 pairs or a constant confidence or error)");
  }
  for (size_t k = 0; k < c.rank_bins.size(); ++k) {
    const ConfidenceBin& b = c.rank_bins[k];
    const std::string bin = StrCat("confbin", k + 1);
    if (b.n > 0) {
      metrics->emplace_back(p + "epe_median_" + bin + "_px", b.error_median);
      metrics->emplace_back(p + "epe_p90_" + bin + "_px", b.error_p90);
    } else {
      absent.push_back(bin + " (empty)");
    }
  }
  std::string text =
      StrCat(p, "calibration: ", c.n, " (confidence, error) pairs; excluded ", c.excluded,
             " (missing detection or no reference); ", c.rank_bins.size(),
             " equal-count confidence bins, 1 = least confident");
  if (!absent.empty()) text += "; absent: " + Join(absent, ", ");
  notes->push_back(text);
}

// ---------------------------------------------------------------------------
// Leaderboard
// ---------------------------------------------------------------------------

namespace {

std::optional<double> Find(const TaskRecord& r, const std::string& name) {
  for (const auto& [n, v] : r.metrics)
    if (n == name) return v;
  return std::nullopt;
}

// The thresholds d of the record's metrics prefix + "pck_<d>px" (no group).
std::vector<double> PckThresholds(const TaskRecord& r, const std::string& prefix) {
  std::vector<double> out;
  const std::string head = prefix + "pck_";
  for (const auto& [n, v] : r.metrics) {
    if (n.rfind(head, 0) != 0 || !EndsWith(n, "px")) continue;
    const std::string mid = n.substr(head.size(), n.size() - head.size() - 2);
    char* end = nullptr;
    const double d = std::strtod(mid.c_str(), &end);
    if (!mid.empty() && end == mid.c_str() + mid.size() && std::isfinite(d)) out.push_back(d);
  }
  std::sort(out.begin(), out.end());
  return out;
}

LeaderboardValue ValueOf(const std::vector<double>& v, double level) {
  const CurveBand b = MeanWithConfidenceBand(
      {0},
      [&] {
        std::vector<std::vector<double>> c;
        for (double x : v) c.push_back({x});
        return c;
      }(),
      level);
  return {b.mean[0], b.lower[0], b.upper[0], b.n};
}

}  // namespace

DetectorLeaderboard BuildDetectorLeaderboard(const std::vector<TaskRecord>& records,
                                             DetectorReference reference, double rank_threshold_px,
                                             double confidence_level) {
  DetectorLeaderboard out;
  out.reference = reference;
  out.prefix = DetectorMetricPrefix(reference);
  out.rank_threshold_px = rank_threshold_px;
  const std::string epe_name = out.prefix + "epe_px";
  const std::string pck_name = out.prefix + "pck_" + Px(rank_threshold_px);
  // One record per (detector, trial): the first ok one with the metrics.
  std::vector<std::string> detectors;
  std::map<std::string, std::vector<const TaskRecord*>> chosen;
  std::set<std::pair<std::string, std::string>> seen;
  std::set<std::string> without;
  for (const TaskRecord& r : records) {
    if (r.status != "ok") continue;
    if (!Find(r, epe_name) || !Find(r, pck_name)) {
      without.insert(r.detector);
      continue;
    }
    if (!seen.insert({r.detector, r.trial_id}).second) continue;
    if (!chosen.count(r.detector)) detectors.push_back(r.detector);
    chosen[r.detector].push_back(&r);
  }
  // No detector with the metrics: no leaderboard of this reference (and
  // nothing to say per detector).
  if (detectors.empty()) return out;
  for (const std::string& d : without)
    if (!chosen.count(d))
      out.notes.push_back(StrCat("detector ", d, ": no ok task has ", epe_name, " and ", pck_name,
                                 ": not in the leaderboard"));
  // The thresholds every chosen record has.
  bool first = true;
  for (const auto& [d, rs] : chosen)
    for (const TaskRecord* r : rs) {
      const std::vector<double> t = PckThresholds(*r, out.prefix);
      if (first) {
        out.thresholds_px = t;
        first = false;
      } else {
        std::vector<double> common;
        std::set_intersection(out.thresholds_px.begin(), out.thresholds_px.end(), t.begin(),
                              t.end(), std::back_inserter(common));
        out.thresholds_px = common;
      }
    }
  for (const std::string& d : detectors) {
    LeaderboardEntry e;
    e.detector = d;
    std::vector<double> epe, pck;
    std::vector<std::vector<double>> curves;
    for (const TaskRecord* r : chosen[d]) {
      e.trials.push_back(r->trial_id);
      epe.push_back(*Find(*r, epe_name));
      pck.push_back(*Find(*r, pck_name));
      std::vector<double> curve;
      for (double t : out.thresholds_px) curve.push_back(*Find(*r, out.prefix + "pck_" + Px(t)));
      curves.push_back(std::move(curve));
    }
    e.trial_epe_px = epe;
    e.epe_px = ValueOf(epe, confidence_level);
    e.pck = ValueOf(pck, confidence_level);
    e.pck_curve = MeanWithConfidenceBand(out.thresholds_px, curves, confidence_level);
    out.entries.push_back(std::move(e));
  }
  std::stable_sort(out.entries.begin(), out.entries.end(),
                   [](const LeaderboardEntry& a, const LeaderboardEntry& b) {
                     if (a.pck.mean != b.pck.mean) return a.pck.mean > b.pck.mean;
                     if (a.epe_px.mean != b.epe_px.mean) return a.epe_px.mean < b.epe_px.mean;
                     return a.detector < b.detector;
                   });
  return out;
}

Figure DetectorLeaderboardFigure(const DetectorLeaderboard& board) {
  if (board.entries.empty()) HB_THROW("DetectorLeaderboardFigure: the leaderboard has no detector");
  const std::string ref = board.reference == DetectorReference::kGroundTruth
                              ? "against the projected ground truth"
                              : "against the other cameras (leave-one-camera-out)";
  Figure fig;
  fig.width_px = 1100;
  fig.columns = 2;
  fig.title = "Detector leaderboard, 2D errors " + ref;
  Panel curve;
  curve.title = "PCK: share of keypoints within d (missing = failure)";
  curve.x_axis.label = "threshold d (px)";
  curve.y_axis.label = "PCK";
  curve.y_axis.min = 0;
  curve.y_axis.max = 1;
  curve.x_axis.min = 0;
  curve.legend = "upper left";
  Panel bars;
  bars.title = StrCat("EPE by rank (PCK@", FormatDouble(board.rank_threshold_px), " px order)");
  bars.x_axis.label = "rank (1 = highest PCK@" + FormatDouble(board.rank_threshold_px) + " px)";
  bars.y_axis.label = "mean EPE of the detected keypoints (px)";
  bars.y_axis.min = 0;
  bars.x_axis.min = 0.5;
  bars.x_axis.max = static_cast<double>(board.entries.size()) + 0.5;
  bars.x_axis.tick_step = 1;  // ranks are integers
  bars.legend = "upper left";
  std::vector<std::string> few;
  for (size_t k = 0; k < board.entries.size(); ++k) {
    const LeaderboardEntry& e = board.entries[k];
    const Color color = PaletteColor(static_cast<int>(k));
    const bool band = e.pck_curve.n >= kMinGroupsForBand;
    if (!band) few.push_back(StrCat(e.detector, " (n = ", e.pck_curve.n, ")"));
    Series s;
    s.label = StrCat(k + 1, ". ", e.detector, ": PCK@", FormatDouble(board.rank_threshold_px), " ",
                     FormatFixed(e.pck.mean, 3), ", EPE ", FormatFixed(e.epe_px.mean, 2), " px");
    // PCK(0) = 0 exactly (no error is < 0): the curve starts at the origin.
    s.x = e.pck_curve.x;
    s.y = e.pck_curve.mean;
    s.x.insert(s.x.begin(), 0.0);
    s.y.insert(s.y.begin(), 0.0);
    if (band) {
      s.band_lower = e.pck_curve.lower;
      s.band_upper = e.pck_curve.upper;
      s.band_lower.insert(s.band_lower.begin(), 0.0);
      s.band_upper.insert(s.band_upper.begin(), 0.0);
    }
    s.color = color;
    s.markers = true;
    curve.series.push_back(s);
    // The bar: the CI as a vertical segment, the mean as a dot.
    const double x = static_cast<double>(k + 1);
    Series mean;
    mean.label = e.detector;
    mean.x = {x};
    mean.y = {e.epe_px.mean};
    mean.color = color;
    mean.markers = true;
    mean.line_width_px = 3;  // dot radius 4.5 px (DrawFigure, results/plot.cc: width + 1.5)
    bars.series.push_back(mean);
    if (e.epe_px.n >= kMinGroupsForBand && std::isfinite(e.epe_px.lower)) {
      Series ci;
      ci.x = {x, x};
      ci.y = {e.epe_px.lower, e.epe_px.upper};
      ci.color = color;
      ci.line_width_px = 6;
      bars.series.push_back(ci);
    } else {
      // Too few trials for a band: the trials themselves, as small dots
      // beside the mean (one series per trial, so no line joins them).
      for (size_t i = 0; i < e.trial_epe_px.size(); ++i) {
        Series trial;
        trial.x = {x + 0.12};
        trial.y = {e.trial_epe_px[i]};
        trial.color = color;
        trial.markers = true;
        trial.line_width_px = 1;
        bars.series.push_back(trial);
      }
    }
  }
  std::string note = StrCat(
      "mean over trials; 95% t interval across trials where a detector has >= ", kMinGroupsForBand,
      " trials");
  if (!few.empty()) note += "; no band for " + Join(few, ", ");
  curve.note = note;
  bars.note = "reference: " + std::string(DetectorReferenceName(board.reference)) + "; metrics " +
              board.prefix + "*; dot beside a mean: one trial (detectors with < " +
              std::to_string(kMinGroupsForBand) + " trials)";
  fig.panels = {curve, bars};
  return fig;
}

}  // namespace hb
