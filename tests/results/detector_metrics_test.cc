#include "results/detector_metrics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <map>
#include <regex>

#include "core/error.h"
#include "tests/results/four_cameras.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::map<std::string, double> AsMap(const std::vector<std::pair<std::string, double>>& m) {
  std::map<std::string, double> out;
  for (const auto& [n, v] : m) {
    EXPECT_TRUE(out.emplace(n, v).second) << "duplicate metric " << n;
    EXPECT_TRUE(std::isfinite(v)) << n << " = " << v;
  }
  return out;
}

// shoulder (arm), wrist, index_tip, thumb_tip (hand; the last two fingertips).
KeypointSet FourPoints() {
  return KeypointSet("four", {"shoulder", "wrist", "index_tip", "thumb_tip"}, {}, {1, 2, 3});
}

// One frame, 3 cameras, the 4 keypoints above, with hand-made errors (px):
//   c0: 1  3  4  6
//   c1: 8  12 -  40     (- = missing detection, reference present)
//   c2: x  20 -  x      (x = no reference)
// Confidence 1 - e / 50 for every detection (lower for larger errors).
DetectorMetricsInput KnownInput() {
  DetectorMetricsInput in;
  in.num_frames = 1, in.num_cameras = 3, in.num_keypoints = 4;
  const double M = -1, X = -2;  // missing, no reference
  const std::vector<double> e = {1, 3, 4, 6, 8, 12, M, 40, X, 20, M, X};
  for (double v : e) {
    in.has_reference.push_back(v == X ? 0 : 1);
    in.error_px.push_back(v >= 0 ? v : kNaN);
    in.confidence.push_back(v >= 0 ? 1 - v / 50 : (v == M ? 0 : 0.7));
  }
  // c1 and c2 occluded.
  in.occluded = {0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1};
  return in;
}

TEST(DetectorMetrics, EpePckAndAucAreExactOnKnownErrors) {
  DetectorMetricsOptions o;
  o.confidence_bins = 2;
  const DetectorMetricsResult r = ComputeDetectorMetrics(KnownInput(), FourPoints(), o);
  // All: 10 with a reference, 8 detected: sorted errors 1 3 4 6 8 12 20 40.
  EXPECT_EQ(r.all.candidates, 12);
  EXPECT_EQ(r.all.with_reference, 10);
  EXPECT_EQ(r.all.detected, 8);
  EXPECT_DOUBLE_EQ(r.all.epe_mean_px, 94.0 / 8);
  EXPECT_DOUBLE_EQ(r.all.epe_median_px, 7);
  ASSERT_EQ(r.all.pck.size(), 3u);
  EXPECT_DOUBLE_EQ(r.all.pck[0], 0.1);  // e < 2: 1
  EXPECT_DOUBLE_EQ(r.all.pck[1], 0.3);  // e < 5: 1 3 4
  EXPECT_DOUBLE_EQ(r.all.pck[2], 0.5);  // e < 10: 1 3 4 6 8
  EXPECT_DOUBLE_EQ(r.all.detected_share, 0.8);
  // AUC = (1/10) sum max(0, 1 - e/30) = (29+27+26+24+22+18+10+0) / 300.
  EXPECT_NEAR(r.all.auc, 156.0 / 300, 1e-15);
  // ... which is the integral of PCK(d) over 0..30 / 30: a fine midpoint sum agrees.
  std::vector<double> sorted = {1, 3, 4, 6, 8, 12, 20, 40};
  double sum = 0;
  const int steps = 300000;
  for (int k = 0; k < steps; ++k) sum += PckAt(sorted, 10, (k + 0.5) * 30.0 / steps);
  EXPECT_NEAR(sum / steps, r.all.auc, 1e-6);
  // PCK at a threshold equal to an error: strict (e < d).
  EXPECT_DOUBLE_EQ(PckAt(sorted, 10, 4), 0.2);

  std::map<std::string, DetectionSummary> g(r.groups.begin(), r.groups.end());
  ASSERT_EQ(r.groups.size(), 5u);
  EXPECT_EQ(r.groups[0].first, "hand");
  EXPECT_EQ(r.groups[1].first, "arm");
  EXPECT_EQ(r.groups[2].first, "fingertips");
  EXPECT_EQ(r.groups[3].first, "visible");
  EXPECT_EQ(r.groups[4].first, "occluded");
  // arm = shoulder: 1, 8 (c2 no reference).
  EXPECT_EQ(g["arm"].with_reference, 2);
  EXPECT_DOUBLE_EQ(g["arm"].epe_mean_px, 4.5);
  EXPECT_DOUBLE_EQ(g["arm"].pck[1], 0.5);
  // hand: 3 4 6 12 40 20 detected, 2 missing -> 8 with a reference.
  EXPECT_EQ(g["hand"].with_reference, 8);
  EXPECT_DOUBLE_EQ(g["hand"].epe_mean_px, 85.0 / 6);
  EXPECT_DOUBLE_EQ(g["hand"].pck[2], 3.0 / 8);
  // fingertips: 4 6 40 detected, 2 missing.
  EXPECT_EQ(g["fingertips"].with_reference, 5);
  EXPECT_DOUBLE_EQ(g["fingertips"].detected_share, 0.6);
  EXPECT_DOUBLE_EQ(g["fingertips"].epe_mean_px, 50.0 / 3);
  EXPECT_DOUBLE_EQ(g["fingertips"].pck[1], 0.2);
  // visible = c0; occluded = c1, c2: 8 12 40 20 detected, 2 missing.
  EXPECT_DOUBLE_EQ(g["visible"].epe_mean_px, 3.5);
  EXPECT_DOUBLE_EQ(g["visible"].pck[1], 0.75);
  EXPECT_EQ(g["occluded"].with_reference, 6);
  EXPECT_DOUBLE_EQ(g["occluded"].pck[2], 1.0 / 6);
  EXPECT_DOUBLE_EQ(g["occluded"].epe_median_px, 16);

  // Calibration: confidence falls with the error -> AUROC 1, rho -1; two
  // equal-count bins: errors 40 20 12 8 (least confident) and 6 4 3 1.
  EXPECT_EQ(r.calibration.n, 8);
  EXPECT_DOUBLE_EQ(r.calibration.auroc_gross, 1);
  EXPECT_NEAR(r.calibration.spearman, -1, 1e-15);

  std::vector<std::pair<std::string, double>> metrics;
  std::vector<std::string> notes;
  AppendDetectorMetrics(r, &metrics, &notes);
  const auto m = AsMap(metrics);
  EXPECT_DOUBLE_EQ(m.at("det_epe_px"), 11.75);
  EXPECT_DOUBLE_EQ(m.at("det_epe_median_px"), 7);
  EXPECT_DOUBLE_EQ(m.at("det_pck_2px"), 0.1);
  EXPECT_DOUBLE_EQ(m.at("det_pck_5px"), 0.3);
  EXPECT_DOUBLE_EQ(m.at("det_pck_10px"), 0.5);
  EXPECT_NEAR(m.at("det_auc_30px"), 0.52, 1e-15);
  EXPECT_DOUBLE_EQ(m.at("det_detected_share"), 0.8);
  EXPECT_DOUBLE_EQ(m.at("det_epe_arm_px"), 4.5);
  EXPECT_DOUBLE_EQ(m.at("det_pck_fingertips_5px"), 0.2);
  EXPECT_DOUBLE_EQ(m.at("det_detected_share_fingertips"), 0.6);
  EXPECT_DOUBLE_EQ(m.at("det_epe_median_occluded_px"), 16);
  EXPECT_TRUE(m.count("det_auc_hand_30px"));
  EXPECT_DOUBLE_EQ(m.at("det_auroc_gross_10px"), 1);
  EXPECT_NEAR(m.at("det_conf_spearman"), -1, 1e-15);
  EXPECT_DOUBLE_EQ(m.at("det_epe_median_confbin1_px"), 16);
  EXPECT_DOUBLE_EQ(m.at("det_epe_median_confbin2_px"), 3.5);
  EXPECT_DOUBLE_EQ(m.at("det_epe_p90_confbin1_px"), 34);  // 20 + 0.7 (40 - 20)
  EXPECT_DOUBLE_EQ(m.at("det_epe_p90_confbin2_px"), 5.4);
  // No agreement name is mixed in.
  for (const auto& [n, v] : m) EXPECT_EQ(n.find("det_agree_"), std::string::npos) << n;
  EXPECT_THAT(notes.front(), HasSubstr("10 keypoints with a reference of 12, 8 detected"));
  EXPECT_THAT(notes.front(), HasSubstr("reference: ground_truth"));

  // The agreement reference names every metric det_agree_*.
  DetectorMetricsInput agree = KnownInput();
  agree.reference = DetectorReference::kAgreement;
  metrics.clear();
  AppendDetectorMetrics(ComputeDetectorMetrics(agree, FourPoints(), o), &metrics, &notes);
  for (const auto& [n, v] : metrics) EXPECT_EQ(n.rfind("det_agree_", 0), 0u) << n;
  EXPECT_DOUBLE_EQ(AsMap(metrics).at("det_agree_pck_5px"), 0.3);
}

TEST(DetectorMetrics, UndefinedValuesAreAbsentAndExplained) {
  DetectorMetricsInput in = KnownInput();
  // Nothing detected: PCK, AUC and detected share are 0, EPE is absent.
  for (size_t i = 0; i < in.size(); ++i) in.error_px[i] = kNaN, in.confidence[i] = 0;
  DetectorMetricsResult r = ComputeDetectorMetrics(in, FourPoints());
  EXPECT_TRUE(r.all.has_pck);
  EXPECT_FALSE(r.all.has_epe);
  std::vector<std::pair<std::string, double>> metrics;
  std::vector<std::string> notes;
  AppendDetectorMetrics(r, &metrics, &notes);
  auto m = AsMap(metrics);
  EXPECT_EQ(m.at("det_pck_5px"), 0);
  EXPECT_EQ(m.at("det_auc_30px"), 0);
  EXPECT_EQ(m.at("det_detected_share"), 0);
  EXPECT_FALSE(m.count("det_epe_px"));
  EXPECT_FALSE(m.count("det_auroc_gross_10px"));
  EXPECT_FALSE(m.count("det_epe_median_confbin1_px"));
  EXPECT_THAT(notes.front(), HasSubstr("nothing detected: no EPE"));
  EXPECT_THAT(notes.back(), HasSubstr("absent: auroc_gross_10px"));
  // No reference at all: nothing but notes.
  for (size_t i = 0; i < in.size(); ++i) in.has_reference[i] = 0;
  metrics.clear(), notes.clear();
  AppendDetectorMetrics(ComputeDetectorMetrics(in, FourPoints()), &metrics, &notes);
  EXPECT_TRUE(metrics.empty());
  EXPECT_THAT(notes.front(), HasSubstr("no keypoint with a reference"));
  // Only small errors: no gross error, so no AUROC (one class), noted.
  in = KnownInput();
  for (double& e : in.error_px)
    if (std::isfinite(e)) e = std::min(e, 9.0);
  metrics.clear(), notes.clear();
  AppendDetectorMetrics(ComputeDetectorMetrics(in, FourPoints()), &metrics, &notes);
  m = AsMap(metrics);
  EXPECT_FALSE(m.count("det_auroc_gross_10px"));
  EXPECT_THAT(notes.back(), HasSubstr("0 of 8 errors > 10 px"));
}

TEST(DetectorMetrics, BadOptionsAndInputsAreClearErrors) {
  const DetectorMetricsInput in = KnownInput();
  DetectorMetricsOptions o;
  o.pck_thresholds_px = {5, 2};
  EXPECT_THAT(testing::ErrorOf([&] { ComputeDetectorMetrics(in, FourPoints(), o); }),
              HasSubstr("DetectorMetricsOptions::pck_thresholds_px[1] = 2 <= the threshold before "
                        "it (5). Violated constraint: strictly increasing"));
  o = {};
  o.pck_thresholds_px = {0};
  EXPECT_THAT(testing::ErrorOf([&] { o.Check(); }), HasSubstr("pck_thresholds_px[0] = 0"));
  o = {};
  o.auc_max_px = std::numeric_limits<double>::infinity();
  EXPECT_THAT(testing::ErrorOf([&] { o.Check(); }), HasSubstr("auc_max_px = inf"));
  o = {};
  o.confidence_bins = 0;
  EXPECT_THAT(testing::ErrorOf([&] { o.Check(); }), HasSubstr("confidence_bins >= 1"));
  DetectorMetricsInput short_input = in;
  short_input.error_px.pop_back();
  EXPECT_THAT(testing::ErrorOf([&] { ComputeDetectorMetrics(short_input, FourPoints()); }),
              HasSubstr("11 errors"));
  EXPECT_THAT(
      testing::ErrorOf([&] { ComputeDetectorMetrics(in, KeypointSet::Builtin("hand_21")); }),
      HasSubstr("has 21 keypoints, the detections 4"));
  // The experiment's metrics block.
  MetricsOptions m;
  m.pck_thresholds_px = {2, 10, 5};
  EXPECT_THAT(
      testing::ErrorOf([&] { m.Check(); }),
      HasSubstr("MetricsOptions::pck_thresholds_px[2] = 5 <= the threshold before it (10)"));
  m = {};
  m.detector_metrics = "gt";
  EXPECT_THAT(testing::ErrorOf([&] { m.Check(); }),
              HasSubstr("MetricsOptions::detector_metrics = 'gt'"));
  m = {};
  m.pck_thresholds_px = {5,
                         std::numeric_limits<double>::infinity()};  // passes the field rule (> 0)
  EXPECT_THAT(testing::ErrorOf([&] { m.Check(); }),
              HasSubstr("MetricsOptions::pck_thresholds_px[1] = inf. Violated constraint: finite"));
  m = {};
  m.pck_auc_max_px = 0;
  EXPECT_THAT(testing::ErrorOf([&] { m.Check(); }), HasSubstr("pck_auc_max_px = 0"));
  m = {};
  m.detector_confidence_bins = 0;
  EXPECT_THAT(testing::ErrorOf([&] { m.Check(); }), HasSubstr("detector_confidence_bins = 0"));
}

TEST(DetectorKeypointGroups, HandArmAndFingertipsOfTheBuiltInSets) {
  auto sizes = [](const KeypointSet& s) {
    std::map<std::string, size_t> out;
    for (const KeypointGroup& g : DetectorKeypointGroups(s)) out[g.name] = g.indices.size();
    return out;
  };
  EXPECT_EQ(sizes(KeypointSet::ArmHand28()),
            (std::map<std::string, size_t>{{"hand", 21}, {"arm", 7}, {"fingertips", 5}}));
  EXPECT_EQ(sizes(KeypointSet::Builtin("hand_21")),
            (std::map<std::string, size_t>{{"hand", 21}, {"fingertips", 5}}));
  // Whole-body sets: both hands' tips through their hand_21 names.
  EXPECT_EQ(sizes(KeypointSet::Builtin("coco_wholebody_133")),
            (std::map<std::string, size_t>{{"hand", 42}, {"arm", 91}, {"fingertips", 10}}));
  const std::vector<KeypointGroup> g = DetectorKeypointGroups(KeypointSet::ArmHand28());
  for (int j : g[2].indices) EXPECT_THAT(KeypointSet::ArmHand28().Name(j), HasSubstr("_tip"));
}

using testing::FourCameras;

// Linear (DLT) triangulation of every (t, j) with >= 2 detections, world,
// metres: exact for noise-free detections.
Points3D Dlt(const Rig& rig, const Observations2D& obs) {
  Points3D out(obs.num_frames(), obs.num_keypoints());
  for (int t = 0; t < obs.num_frames(); ++t)
    for (int j = 0; j < obs.num_keypoints(); ++j) {
      std::vector<Eigen::Matrix<double, 2, 4>> rows;
      for (int c = 0; c < obs.num_cameras(); ++c) {
        const Detection2D& d = obs.at(t, c, j);
        if (d.IsMissing()) continue;
        // Pinhole fx = fy = 500, cx 320, cy 240: normalised coordinates.
        const double x = (d.u - 320) / 500, y = (d.v - 240) / 500;
        Eigen::Matrix<double, 3, 4> P;
        P << rig[c].cam_from_world().R(), rig[c].cam_from_world().t();
        Eigen::Matrix<double, 2, 4> a;
        a.row(0) = x * P.row(2) - P.row(0);
        a.row(1) = y * P.row(2) - P.row(1);
        rows.push_back(a);
      }
      if (rows.size() < 2) continue;
      Eigen::MatrixXd A(2 * rows.size(), 4);
      for (size_t k = 0; k < rows.size(); ++k) A.middleRows<2>(2 * k) = rows[k];
      const Eigen::Vector4d h =
          Eigen::JacobiSVD<Eigen::MatrixXd>(A, Eigen::ComputeFullV).matrixV().col(3);
      out.at(t, j) = h.head<3>() / h(3);
    }
  return out;
}

TEST(DetectorMetrics, GroundTruthAndAgreementReferencesOnAKnownRig) {
  const Rig rig = FourCameras();
  const KeypointSet set = FourPoints();
  GroundTruth truth;
  truth.keypoints_in_world = Points3D(2, 4);
  for (int t = 0; t < 2; ++t)
    for (int j = 0; j < 4; ++j)
      truth.keypoints_in_world.at(t, j) = Eigen::Vector3d(0.05 * j - 0.1, 0.02 * t, 0.03 * j);
  Observations2D obs(2, 4, set, 30);
  // Camera c2 is off by (3, 4) = 5 px on every detection, the others exact;
  // c3 misses keypoint 0 of frame 0.
  for (int t = 0; t < 2; ++t)
    for (int c = 0; c < 4; ++c)
      for (int j = 0; j < 4; ++j) {
        if (t == 0 && c == 3 && j == 0) continue;
        const Eigen::Vector2d q = rig[c].Project(truth.keypoints_in_world.at(t, j));
        obs.Set(t, c, j, q.x() + (c == 2 ? 3 : 0), q.y() + (c == 2 ? 4 : 0), 0.9);
      }
  truth.occluded.assign(2 * 4 * 4, 0);
  truth.occluded[(1 * 4 + 2) * 4 + 3] = 1;  // frame 1, c2, thumb_tip
  DetectorMetricsOptions o;
  o.pck_thresholds_px = {1, 6};
  const DetectorMetricsResult gt =
      ComputeDetectorMetrics(GroundTruthMetricsInput(rig, obs, truth), set, o);
  // 32 with a reference, 31 detected: 23 exact, 8 at 5 px.
  EXPECT_EQ(gt.all.with_reference, 32);
  EXPECT_EQ(gt.all.detected, 31);
  EXPECT_NEAR(gt.all.epe_mean_px, 8 * 5.0 / 31, 1e-9);
  EXPECT_DOUBLE_EQ(gt.all.pck[0], 23.0 / 32);
  EXPECT_DOUBLE_EQ(gt.all.pck[1], 31.0 / 32);
  ASSERT_EQ(gt.groups.back().first, "occluded");
  EXPECT_EQ(gt.groups.back().second.with_reference, 1);
  EXPECT_NEAR(gt.groups.back().second.epe_mean_px, 5, 1e-9);

  // Agreement through a real triangulation of the other three cameras: c2's
  // reference is the truth (the others are exact) -> 5 px; c0, c1, c3's
  // references include c2's offset, so their errors are > 0 but small.
  const DetectorMetricsInput ai = AgreementMetricsInput(rig, obs, Dlt, {}, truth.occluded);
  EXPECT_EQ(ai.reference, DetectorReference::kAgreement);
  for (int t = 0; t < 2; ++t)
    for (int j = 0; j < 4; ++j)
      EXPECT_NEAR(ai.error_px[(t * 4 + 2) * 4 + j], 5, 1e-6) << t << " " << j;
  const DetectorMetricsResult ag = ComputeDetectorMetrics(ai, set, o);
  EXPECT_EQ(ag.all.with_reference, 32);
  EXPECT_EQ(ag.all.detected, 31);
  EXPECT_EQ(ag.groups.back().first, "occluded");
  // Off the imager is no reference: move the truth of keypoint 1 far to the side.
  GroundTruth off = truth;
  for (int t = 0; t < 2; ++t) off.keypoints_in_world.at(t, 1) = Eigen::Vector3d(0, 2.5, 0);
  const DetectorMetricsInput oi = GroundTruthMetricsInput(rig, obs, off);
  EXPECT_EQ(ComputeDetectorMetrics(oi, set, o).all.with_reference, 24);
  // Sizes.
  GroundTruth bad = truth;
  bad.occluded.pop_back();
  EXPECT_THAT(testing::ErrorOf([&] { GroundTruthMetricsInput(rig, obs, bad); }),
              HasSubstr("31 occlusion flags"));
  EXPECT_THAT(testing::ErrorOf([&] {
                AgreementMetricsInput(Rig({rig[0], rig[1]}), obs.SelectCameras({0, 1}), Dlt);
              }),
              HasSubstr("at least 3"));
}

TaskRecord Record(const std::string& trial, const std::string& det, const std::string& method,
                  double epe, double pck5, double pck10) {
  TaskRecord r;
  r.trial_id = trial;
  r.detector = det;
  r.method = method;
  r.status = "ok";
  r.metrics = {
      {"gc_10px", 0.5}, {"det_epe_px", epe}, {"det_pck_5px", pck5}, {"det_pck_10px", pck10}};
  return r;
}

TEST(DetectorLeaderboard, MeansAndIntervalsAcrossTrialsRanked) {
  std::vector<TaskRecord> records;
  // Detector "weak" on 3 trials, "strong" on 3 trials, each with two methods
  // (the same detector metrics; the second method's copy must not count twice).
  const double weak_epe[3] = {6, 8, 10}, strong_epe[3] = {2, 3, 4};
  for (int k = 0; k < 3; ++k)
    for (const char* m : {"a", "b"}) {
      records.push_back(
          Record("t" + std::to_string(k), "weak", m, weak_epe[k], 0.2 + 0.1 * k, 0.5));
      records.push_back(Record("t" + std::to_string(k), "strong", m, strong_epe[k], 0.7, 0.9));
    }
  TaskRecord failed = Record("t9", "strong", "a", 100, 0, 0);
  failed.status = "failed";
  records.push_back(failed);
  TaskRecord none;
  none.trial_id = "t0", none.detector = "blind", none.method = "a", none.status = "ok";
  records.push_back(none);
  const DetectorLeaderboard b = BuildDetectorLeaderboard(records, DetectorReference::kGroundTruth);
  ASSERT_EQ(b.entries.size(), 2u);
  EXPECT_EQ(b.entries[0].detector, "strong");  // higher PCK@5 first
  EXPECT_EQ(b.entries[1].detector, "weak");
  EXPECT_EQ(b.thresholds_px, (std::vector<double>{5, 10}));
  const LeaderboardEntry& w = b.entries[1];
  EXPECT_EQ(w.epe_px.n, 3);
  EXPECT_EQ(w.trials, (std::vector<std::string>{"t0", "t1", "t2"}));
  EXPECT_DOUBLE_EQ(w.epe_px.mean, 8);
  // sd = 2, t_{0.975, 2} = 4.302652729911275: half width 4.3027 * 2 / sqrt(3).
  EXPECT_NEAR(w.epe_px.upper - 8, 4.302652729911275 * 2 / std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(w.pck.mean, 0.3, 1e-15);
  EXPECT_NEAR(w.pck_curve.mean[1], 0.5, 1e-15);
  ASSERT_EQ(b.notes.size(), 1u);
  EXPECT_THAT(b.notes[0], HasSubstr("detector blind"));
  // No agreement metrics: an empty agreement leaderboard.
  const DetectorLeaderboard agree =
      BuildDetectorLeaderboard(records, DetectorReference::kAgreement);
  EXPECT_TRUE(agree.entries.empty());
  EXPECT_TRUE(agree.notes.empty());

  // The figure: two panels, one curve per detector, deterministic SVG.
  const Figure fig = DetectorLeaderboardFigure(b);
  fig.Check();
  ASSERT_EQ(fig.panels.size(), 2u);
  EXPECT_EQ(fig.panels[0].series.size(), 2u);
  EXPECT_THAT(fig.panels[0].series[0].label, HasSubstr("1. strong"));
  EXPECT_FALSE(fig.panels[0].series[0].band_lower.empty());  // n = 3 >= kMinGroupsForBand
  testing::TempDir dir;
  WriteFigureSvg(fig, dir.File("a.svg"));
  WriteFigureSvg(DetectorLeaderboardFigure(b), dir.File("b.svg"));
  // cairo numbers its surfaces per process ("surface2", "surface9"): the only
  // difference between two drawings in one process (a fresh process writes
  // the same file; ReportCommand.DetectorLeaderboardIsWrittenAndIdenticalTwice).
  const std::regex surface("surface[0-9]+");
  const std::string a =
      std::regex_replace(testing::ReadFile(dir.File("a.svg")), surface, "surface");
  EXPECT_EQ(a, std::regex_replace(testing::ReadFile(dir.File("b.svg")), surface, "surface"));
  EXPECT_THAT(a, HasSubstr(">1. strong: PCK@5 0.700, EPE 3.00 px</text>"));
  EXPECT_THAT(testing::ErrorOf([] { DetectorLeaderboardFigure(DetectorLeaderboard{}); }),
              HasSubstr("no detector"));
}

}  // namespace
}  // namespace hb
