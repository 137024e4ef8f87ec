#include "synthetic/detector_error.h"

#include "core/angles.h"
#include "tests/testing.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <numeric>

#include "core/error.h"
#include "synthetic/rigs.h"
#include <iostream>
#include "core/kinematics.h"
#include "core/marker_map.h"
#include "synthetic/trial.h"

namespace hb {
namespace {

using ::testing::HasSubstr;


// A hand-like 28-point trajectory around the flir8 target: the wrist wanders
// a few centimetres, the hand pronates and supinates, the fingers flex. Only
// plausible geometry matters here (sizes, spacing, which points neighbour
// which), not anatomy.
Points3D MakeArmHandMotion(int num_frames, double fps_hz, const Eigen::Vector3d& target) {
  const KeypointSet& kp = KeypointSet::ArmHand28();
  Points3D p(num_frames, kp.size());
  for (int t = 0; t < num_frames; ++t) {
    const double s = t / fps_hz;
    const Eigen::Vector3d wrist =
        target + Eigen::Vector3d(0.08 * std::sin(2 * kPi * s / 4), 0.06 * std::sin(2 * kPi * s / 3),
                                 0.05 * std::sin(2 * kPi * s / 5));
    const double pronation = 1.3 * std::sin(2 * kPi * s / 6);
    const double flexion = 0.6 + 0.5 * std::sin(2 * kPi * s / 2.5);
    const Eigen::Vector3d forward(1, 0, 0);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(pronation, forward).toRotationMatrix();
    const Eigen::Vector3d side = R * Eigen::Vector3d(0, 1, 0), palm = R * Eigen::Vector3d(0, 0, -1);
    auto set = [&](const char* name, const Eigen::Vector3d& x) { p.at(t, kp.IndexOf(name)) = x; };
    set("wrist", wrist);
    set("wrist_radial", wrist + 0.025 * side - 0.01 * forward);
    set("wrist_ulnar", wrist - 0.025 * side - 0.01 * forward);
    set("elbow_lateral", wrist - 0.26 * forward + 0.03 * side);
    set("elbow_medial", wrist - 0.26 * forward - 0.03 * side);
    set("shoulder", Eigen::Vector3d(0.0, -0.2, 1.15));
    set("clavicle", Eigen::Vector3d(0.02, -0.1, 1.2));
    set("sternum", Eigen::Vector3d(0.08, 0.0, 1.15));
    const char* digits[5] = {"thumb", "index", "middle", "ring", "little"};
    const double spread[5] = {0.03, 0.022, 0.005, -0.012, -0.028};
    const double lengths[4] = {0.04, 0.035, 0.025, 0.02};
    for (int d = 0; d < 5; ++d) {
      const char* joints[4] = {"mcp", "pip", "dip", "tip"};
      const char* thumb_joints[4] = {"cmc", "mcp", "ip", "tip"};
      Eigen::Vector3d x = wrist + (d == 0 ? 0.02 : 0.07) * forward + spread[d] * side;
      Eigen::Vector3d dir = d == 0 ? Eigen::Vector3d((forward + side).normalized()) : forward;
      for (int k = 0; k < 4; ++k) {
        set((std::string(digits[d]) + "_" + (d == 0 ? thumb_joints[k] : joints[k])).c_str(), x);
        // Each joint flexes the digit towards the palm.
        dir = (std::cos(flexion * 0.5) * dir + std::sin(flexion * 0.5) * palm).normalized();
        x += lengths[k] * dir;
      }
    }
  }
  return p;
}

// The options of the ideal world (none of the realism factors, the
// error-ranking confidence): the tests below check one property at a time and
// switch on what they test.
SyntheticErrorOptions Ideal() { return SyntheticErrorPreset("rtm_hand5", "ideal"); }

struct Scene {
  SyntheticRig rig;
  GroundTruth gt;
  DetectorInput input;
};

// flir8 + the motion; every fifth (frame, camera, keypoint) occluded when asked.
std::unique_ptr<Scene> MakeScene(int num_frames, bool occlusion = false) {
  auto scene = std::make_unique<Scene>();
  scene->rig = MakeRig(RigPresetOptions());
  scene->gt.keypoints_in_world =
      MakeArmHandMotion(num_frames, scene->rig.fps_hz, scene->rig.target_in_world);
  const int C = static_cast<int>(scene->rig.rig.size()), J = 28;
  if (occlusion) {
    scene->gt.occluded.resize(static_cast<size_t>(num_frames) * C * J);
    for (size_t i = 0; i < scene->gt.occluded.size(); ++i)
      scene->gt.occluded[i] = (i * 7919 % 5) == 0;
  }
  scene->input.rig = &scene->rig.rig;
  scene->input.keypoints = &KeypointSet::ArmHand28();
  scene->input.ground_truth = &scene->gt;
  scene->input.num_frames = num_frames;
  scene->input.fps_hz = scene->rig.fps_hz;
  scene->input.seed = 17;
  return scene;
}

// A quiet model: only the noise, so its statistics can be measured.
SyntheticErrorOptions NoiseOnly() {
  SyntheticErrorOptions o = Ideal();
  o.outlier_rate = 0;
  o.swap_rate = 0;
  o.dropout_rate = 0;
  o.difficulty.assign(28, 1.0);
  o.scale_with_hand_size = false;
  return o;
}

size_t Index(const Scene& s, int t, int c, int j) {
  return (static_cast<size_t>(t) * s.rig.rig.size() + c) * 28 + j;
}

// Mean Euclidean error of emitted detections, recomputed from the
// observations and the ground truth (independently of the detector's record).
double MeasuredEpe(const Scene& s, const Observations2D& obs) {
  double sum = 0;
  size_t n = 0;
  for (int t = 0; t < obs.num_frames(); ++t)
    for (int c = 0; c < obs.num_cameras(); ++c)
      for (int j = 0; j < 28; ++j) {
        const Detection2D& d = obs.at(t, c, j);
        if (d.IsMissing()) continue;
        const Eigen::Vector2d q = s.rig.rig[c].Project(s.gt.keypoints_in_world.at(t, j));
        sum += (Eigen::Vector2d(d.u, d.v) - q).norm();
        ++n;
      }
  return sum / n;
}

double Mean(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / v.size();
}

std::vector<double> Ranks(const std::vector<double>& v) {
  std::vector<size_t> order(v.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (size_t i = 0; i < order.size(); ++i) r[order[i]] = static_cast<double>(i);
  return r;
}

double Correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const double ma = Mean(a), mb = Mean(b);
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

// FNV-1a over the bytes of every detection (u, v, confidence) and kind: a
// fingerprint of a Detect call's whole output.
uint64_t Fingerprint(const SyntheticDetections& d) {
  uint64_t h = 1469598103934665603ull;
  auto add = [&](const void* data, size_t n) {
    const unsigned char* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  };
  for (const Detection2D& x : d.observations.data()) {
    add(&x.u, sizeof(double));
    add(&x.v, sizeof(double));
    add(&x.confidence, sizeof(double));
  }
  add(d.kind.data(), d.kind.size() * sizeof(DetectionKind));
  return h;
}

TEST(SyntheticError, NewOptionsOffReproduceTheOldDetectionsBitForBit) {
  // Fingerprints of every preset's detections on the occluded test scene,
  // recorded with the detector before surface bias, persistent swaps and
  // bursts existed (commit a6b7783). With those options off (the defaults)
  // the output must not change by a bit.
  const auto scene = MakeScene(120, /*occlusion=*/true);
  const std::map<std::string, uint64_t> golden = {
      {"freihand", 0xd41029742b226fc2ull}, {"halpe", 0x50e96c318d2708e2ull},
      {"hrnet_onehand10k", 0x12566bfae4f737f7ull}, {"rtm_coco", 0x52172ee8ef071885ull},
      {"rtm_hand5", 0xf5d607a60359258dull},
  };
  for (const std::string& preset : SyntheticErrorPresetNames()) {
    const SyntheticDetections d =
        SyntheticErrorDetector(SyntheticErrorPreset(preset, "ideal")).DetectWithDetails(scene->input);
    EXPECT_EQ(Fingerprint(d), golden.at(preset)) << preset << ": 0x" << std::hex << Fingerprint(d);
  }
}

TEST(SyntheticError, MeasuredEpeHitsTheTargetForEveryPreset) {
  const auto scene = MakeScene(300, /*occlusion=*/true);
  for (const std::string& preset : SyntheticErrorPresetNames()) {
    const SyntheticErrorOptions o = SyntheticErrorPreset(preset, "ideal");
    const SyntheticDetections d = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
    const double epe = MeasuredEpe(*scene, d.observations);
    // The requirement is 5%; the scale solve makes it exact up to rounding.
    EXPECT_NEAR(epe, o.epe_px, 0.05 * o.epe_px) << preset;
    EXPECT_NEAR(epe, o.epe_px, 1e-9 * o.epe_px) << preset;
    EXPECT_NEAR(d.measured_epe_px, epe, 1e-9 * epe) << preset;
    // Each kind occurs about as often as its rate says.
    size_t visible = 0, outliers = 0, dropped = 0;
    for (DetectionKind k : d.kind) {
      visible += k != DetectionKind::kMissing;
      outliers += k == DetectionKind::kOutlier;
      dropped += k == DetectionKind::kDropped;
    }
    EXPECT_GT(visible, 50000u);
    // Binomial spread: sd = sqrt(n p) / n, at most 0.0013 here; 5 sd bounds.
    EXPECT_NEAR(static_cast<double>(dropped) / visible, o.dropout_rate, 0.0065) << preset;
    // Swaps move outliers between slots, never add or remove one.
    EXPECT_NEAR(static_cast<double>(outliers) / (visible - dropped), o.outlier_rate, 0.0065)
        << preset;
  }
}

TEST(SyntheticError, HighEpePresetsAreWorseEverywhere) {
  // The paper's ordering: HRNet/OneHand10k and Halpe are far worse than the
  // RTMPose and FreiHand models, also at the median (not only in outliers).
  const auto scene = MakeScene(150);
  auto median_error = [&](const char* preset) {
    const SyntheticDetections d =
        SyntheticErrorDetector(SyntheticErrorPreset(preset, "ideal")).DetectWithDetails(scene->input);
    std::vector<double> e;
    for (double x : d.error_px)
      if (!std::isnan(x)) e.push_back(x);
    std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
    return e[e.size() / 2];
  };
  EXPECT_LT(median_error("freihand"), median_error("rtm_hand5"));
  EXPECT_LT(median_error("rtm_hand5"), median_error("hrnet_onehand10k"));
  EXPECT_LT(median_error("hrnet_onehand10k"), median_error("halpe"));
}

TEST(SyntheticError, ConfidenceRanksErrors) {
  const auto scene = MakeScene(200, /*occlusion=*/true);
  const SyntheticDetections d =
      SyntheticErrorDetector(Ideal()).DetectWithDetails(scene->input);
  std::vector<double> conf, err;
  for (size_t i = 0; i < d.error_px.size(); ++i) {
    if (std::isnan(d.error_px[i])) continue;
    err.push_back(d.error_px[i]);
    conf.push_back(d.observations.data()[i].confidence);
    ASSERT_GT(conf.back(), 0);
    ASSERT_LE(conf.back(), 1);
  }
  std::vector<size_t> order(conf.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return conf[a] > conf[b]; });
  const size_t third = order.size() / 3;
  double tercile[3] = {0, 0, 0};
  for (size_t i = 0; i < 3 * third; ++i) tercile[i / third] += err[order[i]] / third;
  EXPECT_LT(tercile[0], tercile[1]);
  EXPECT_LT(tercile[1], tercile[2]);
  const double spearman = Correlation(Ranks(conf), Ranks(err));
  EXPECT_LT(spearman, -0.3);
  // A threshold of 0.5 keeps most inliers and drops most outliers.
  size_t outliers = 0, outliers_kept = 0;
  for (size_t i = 0; i < d.kind.size(); ++i)
    if (d.kind[i] == DetectionKind::kOutlier) {
      ++outliers;
      outliers_kept += d.observations.data()[i].confidence >= 0.5;
    }
  EXPECT_LT(static_cast<double>(outliers_kept) / outliers, 0.2);
}

TEST(SyntheticError, OccludedPointsHaveLargerErrorAndLowerConfidence) {
  const auto scene = MakeScene(200, /*occlusion=*/true);
  SyntheticErrorOptions o = NoiseOnly();
  const SyntheticDetections d = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  std::vector<double> err[2], conf[2];
  for (size_t i = 0; i < d.kind.size(); ++i) {
    if (d.kind[i] != DetectionKind::kInlier) continue;
    const int occ = scene->gt.occluded[i];
    err[occ].push_back(d.error_px[i]);
    conf[occ].push_back(d.observations.data()[i].confidence);
  }
  ASSERT_GT(err[1].size(), 5000u);
  // The noise of occluded points is 2.5 times larger.
  EXPECT_NEAR(Mean(err[1]) / Mean(err[0]), o.occluded_error_factor, 0.15);
  EXPECT_LT(Mean(conf[1]), Mean(conf[0]) - 0.2);
}

TEST(SyntheticError, DropoutRateIsMeasuredRate) {
  const auto scene = MakeScene(200);
  SyntheticErrorOptions o = NoiseOnly();
  o.dropout_rate = 0.12;
  const SyntheticDetections d = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  size_t visible = 0, dropped = 0, missing_obs = 0;
  for (size_t i = 0; i < d.kind.size(); ++i) {
    visible += d.kind[i] != DetectionKind::kMissing;
    dropped += d.kind[i] == DetectionKind::kDropped;
    missing_obs += d.observations.data()[i].IsMissing();
  }
  // n ~ 40k: sd of the rate 0.0016; 5 sd.
  EXPECT_NEAR(static_cast<double>(dropped) / visible, 0.12, 0.008);
  EXPECT_EQ(missing_obs, d.kind.size() - visible + dropped);
}

TEST(SyntheticError, OutliersLieInTheDilatedHandBox) {
  const auto scene = MakeScene(100);
  SyntheticErrorOptions o = NoiseOnly();
  o.outlier_rate = 0.2;
  o.epe_px = 40;  // 20% outliers of ~90 px need a target above their share
  o.outlier_box_dilation_px = 60;
  const SyntheticDetections d = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  const std::vector<int>& hand = KeypointSet::ArmHand28().hand_indices();
  int checked = 0;
  for (int t = 0; t < 100; ++t)
    for (int c = 0; c < 8; ++c) {
      Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
      for (int j : hand) {
        if (d.kind[Index(*scene, t, c, j)] == DetectionKind::kMissing) continue;
        const Eigen::Vector2d q = scene->rig.rig[c].Project(scene->gt.keypoints_in_world.at(t, j));
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
      }
      for (int j : hand) {
        if (d.kind[Index(*scene, t, c, j)] != DetectionKind::kOutlier) continue;
        const Detection2D& det = d.observations.at(t, c, j);
        EXPECT_GE(det.u, lo.x() - 60 - 1e-9);
        EXPECT_LE(det.u, hi.x() + 60 + 1e-9);
        EXPECT_GE(det.v, lo.y() - 60 - 1e-9);
        EXPECT_LE(det.v, hi.y() + 60 + 1e-9);
        ++checked;
      }
    }
  EXPECT_GT(checked, 2000);
}

TEST(SyntheticError, SwapsExchangeAdjacentDigits) {
  const auto scene = MakeScene(200);
  SyntheticErrorOptions o = NoiseOnly();
  o.swap_rate = 0.05;
  const SyntheticDetections d = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  const KeypointSet& kp = KeypointSet::ArmHand28();
  const int index_tip = kp.IndexOf("index_tip"), middle_tip = kp.IndexOf("middle_tip");
  int swapped_frames = 0, views = 0;
  for (int t = 0; t < 200; ++t)
    for (int c = 0; c < 8; ++c) {
      if (d.kind[Index(*scene, t, c, index_tip)] == DetectionKind::kMissing ||
          d.kind[Index(*scene, t, c, middle_tip)] == DetectionKind::kMissing)
        continue;
      ++views;
      if (d.kind[Index(*scene, t, c, index_tip)] != DetectionKind::kSwapped) continue;
      // The index tip's detection sits at one of its neighbours' tips, and
      // the whole digit swapped with it.
      const Detection2D& det = d.observations.at(t, c, index_tip);
      const Eigen::Vector2d m =
          scene->rig.rig[c].Project(scene->gt.keypoints_in_world.at(t, middle_tip));
      const Eigen::Vector2d th =
          scene->rig.rig[c].Project(scene->gt.keypoints_in_world.at(t, kp.IndexOf("thumb_tip")));
      const double to_neighbour = std::min((Eigen::Vector2d(det.u, det.v) - m).norm(),
                                           (Eigen::Vector2d(det.u, det.v) - th).norm());
      EXPECT_LT(to_neighbour, 8 * d.noise_scale * 3) << "frame " << t << " camera " << c;
      EXPECT_EQ(d.kind[Index(*scene, t, c, kp.IndexOf("index_mcp"))], DetectionKind::kSwapped);
      ++swapped_frames;
    }
  // The index digit takes part in two pairs: P(swapped) ~ 2 * 0.05 less the
  // overlap; 5 sd of the binomial.
  const double rate = static_cast<double>(swapped_frames) / views;
  EXPECT_GT(rate, 0.075);
  EXPECT_LT(rate, 0.11);
}

TEST(SyntheticError, ErrorGrowsWithTheHandsSizeInTheView) {
  const auto scene = MakeScene(200);
  SyntheticErrorOptions o = NoiseOnly();
  o.scale_with_hand_size = true;
  o.dof = 1e9;
  const SyntheticDetections d = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  // Per camera: mean hand-box diagonal and mean inlier error.
  std::vector<double> diag(8, 0), err(8, 0), n(8, 0);
  for (int t = 0; t < 200; ++t)
    for (int c = 0; c < 8; ++c) {
      Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
      for (int j : KeypointSet::ArmHand28().hand_indices()) {
        const Eigen::Vector2d q = scene->rig.rig[c].Project(scene->gt.keypoints_in_world.at(t, j));
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
      }
      diag[c] += (hi - lo).norm() / 200;
      for (int j = 0; j < 28; ++j)
        if (d.kind[Index(*scene, t, c, j)] == DetectionKind::kInlier) {
          err[c] += d.error_px[Index(*scene, t, c, j)];
          ++n[c];
        }
    }
  const int big = static_cast<int>(std::max_element(diag.begin(), diag.end()) - diag.begin());
  const int small = static_cast<int>(std::min_element(diag.begin(), diag.end()) - diag.begin());
  ASSERT_GT(diag[big], 1.5 * diag[small]);
  // Error ratio follows the size ratio (sampling spread of ~5000 errors: 2%).
  EXPECT_NEAR((err[big] / n[big]) / (err[small] / n[small]), diag[big] / diag[small],
              0.1 * diag[big] / diag[small]);
}

TEST(SyntheticError, FingertipsAreWorseThanMcps) {
  const auto scene = MakeScene(200);
  SyntheticErrorOptions o = NoiseOnly();
  o.difficulty.clear();  // built-in profile
  const SyntheticDetections d = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  const KeypointSet& kp = KeypointSet::ArmHand28();
  std::vector<double> tips, mcps;
  for (int t = 0; t < 200; ++t)
    for (int c = 0; c < 8; ++c)
      for (const char* digit : {"index", "middle", "ring", "little"}) {
        const double e_tip = d.error_px[Index(*scene, t, c, kp.IndexOf(std::string(digit) + "_tip"))];
        const double e_mcp = d.error_px[Index(*scene, t, c, kp.IndexOf(std::string(digit) + "_mcp"))];
        if (!std::isnan(e_tip)) tips.push_back(e_tip);
        if (!std::isnan(e_mcp)) mcps.push_back(e_mcp);
      }
  EXPECT_GT(Mean(tips), 1.4 * Mean(mcps));  // profile ratio 1.35 / 0.8 = 1.69
  const std::vector<double> profile = DefaultDifficulty(kp);
  EXPECT_NEAR(Mean(profile), 1.0, 1e-12);
  EXPECT_GT(profile[kp.IndexOf("index_tip")], profile[kp.IndexOf("index_mcp")]);
}

// Sample kurtosis of the x components of the inlier errors.
double InlierKurtosis(const Scene& s, const SyntheticDetections& d) {
  double m2 = 0, m4 = 0;
  size_t n = 0;
  for (int t = 0; t < d.observations.num_frames(); ++t)
    for (int c = 0; c < 8; ++c)
      for (int j = 0; j < 28; ++j) {
        if (d.kind[Index(s, t, c, j)] != DetectionKind::kInlier) continue;
        const double dx =
            d.observations.at(t, c, j).u - s.rig.rig[c].Project(s.gt.keypoints_in_world.at(t, j)).x();
        m2 += dx * dx;
        m4 += dx * dx * dx * dx;
        ++n;
      }
  m2 /= n;
  m4 /= n;
  return m4 / (m2 * m2);
}

TEST(SyntheticError, StudentTNoiseHasHeavierTailsThanNormal) {
  const auto scene = MakeScene(300);
  SyntheticErrorOptions o = NoiseOnly();
  o.jitter_correlation_s = 0;  // AR(1) averaging would thin the tails
  o.dof = 5;                   // kurtosis 3 + 6 / (5 - 4) = 9
  const double k_t = InlierKurtosis(*scene, SyntheticErrorDetector(o).DetectWithDetails(scene->input));
  o.dof = 1e9;
  const double k_normal =
      InlierKurtosis(*scene, SyntheticErrorDetector(o).DetectWithDetails(scene->input));
  // n ~ 60k: sd of the normal's sample kurtosis sqrt(24 / n) = 0.02.
  EXPECT_NEAR(k_normal, 3, 0.1);
  EXPECT_GT(k_t, 5);
}

// Pooled lag-1 autocorrelation of the x error of inliers, per (camera, keypoint).
double Lag1Autocorrelation(const Scene& s, const SyntheticDetections& d) {
  double num = 0, den = 0;
  const int T = d.observations.num_frames();
  for (int c = 0; c < 8; ++c)
    for (int j = 0; j < 28; ++j) {
      std::vector<double> x(T, NAN);
      for (int t = 0; t < T; ++t)
        if (d.kind[Index(s, t, c, j)] == DetectionKind::kInlier)
          x[t] = d.observations.at(t, c, j).u -
                 s.rig.rig[c].Project(s.gt.keypoints_in_world.at(t, j)).x();
      for (int t = 0; t < T; ++t) {
        if (std::isnan(x[t])) continue;
        den += x[t] * x[t];
        if (t + 1 < T && !std::isnan(x[t + 1])) num += x[t] * x[t + 1];
      }
    }
  return num / den;
}

TEST(SyntheticError, JitterIsAr1WithTheConfiguredCorrelationTime) {
  const auto scene = MakeScene(600);
  SyntheticErrorOptions o = NoiseOnly();
  o.dof = 1e9;
  o.jitter_correlation_s = 0.2;
  const double rho = std::exp(-1 / (30 * 0.2));  // 0.846
  const double r1 = Lag1Autocorrelation(*scene, SyntheticErrorDetector(o).DetectWithDetails(scene->input));
  // ~220 series of 600 frames; the estimate's sd is about 0.005.
  EXPECT_GT(r1, 0);
  EXPECT_NEAR(r1, rho, 0.03);
  o.jitter_correlation_s = 0;
  EXPECT_NEAR(Lag1Autocorrelation(*scene, SyntheticErrorDetector(o).DetectWithDetails(scene->input)),
              0, 0.02);
}

TEST(SyntheticError, SameSeedIsBitIdenticalOtherSeedsDiffer) {
  const auto scene = MakeScene(60, true);
  const SyntheticErrorOptions o = SyntheticErrorPreset("hrnet_onehand10k", "ideal");
  const Observations2D a = SyntheticErrorDetector(o).Detect(scene->input);
  const Observations2D b = SyntheticErrorDetector(o).Detect(scene->input);
  ASSERT_EQ(a.data().size(), b.data().size());
  EXPECT_EQ(std::memcmp(a.data().data(), b.data().data(), a.data().size() * sizeof(Detection2D)), 0);
  SyntheticErrorOptions o2 = o;
  o2.seed = 1;
  const Observations2D c = SyntheticErrorDetector(o2).Detect(scene->input);
  DetectorInput input2 = scene->input;
  input2.seed = 18;
  const Observations2D e = SyntheticErrorDetector(o).Detect(input2);
  int same_c = 0, same_e = 0, emitted = 0;
  for (size_t i = 0; i < a.data().size(); ++i) {
    if (a.data()[i].IsMissing()) continue;
    ++emitted;
    same_c += a.data()[i].u == c.data()[i].u;
    same_e += a.data()[i].u == e.data()[i].u;
  }
  EXPECT_GT(emitted, 5000);
  EXPECT_EQ(same_c, 0);
  EXPECT_EQ(same_e, 0);
}

// The scene's input with the rig's cameras in reverse order and the
// occlusion mask (indexed by camera) reordered to match.
struct Reversed {
  explicit Reversed(const Scene& scene)
      : rig(std::vector<Camera>(scene.rig.rig.cameras().rbegin(), scene.rig.rig.cameras().rend())),
        gt(scene.gt),
        input(scene.input) {
    const int T = scene.input.num_frames, C = static_cast<int>(rig.size());
    for (int t = 0; t < T; ++t)
      for (int c = 0; c < C; ++c)
        for (int j = 0; j < 28; ++j)
          gt.occluded[Index(scene, t, c, j)] = scene.gt.occluded[Index(scene, t, C - 1 - c, j)];
    input.rig = &rig;
    input.ground_truth = &gt;
  }
  Reversed(const Reversed&) = delete;
  Reversed& operator=(const Reversed&) = delete;
  Rig rig;
  GroundTruth gt;
  DetectorInput input;
};

TEST(SyntheticError, ResultsDoNotDependOnCameraOrder) {
  // Streams are keyed by camera and keypoint names: the same camera gets the
  // same noise wherever it sits in the rig. (The solved scale sums the same
  // numbers in another order, so agreement is to rounding, not bits.)
  const auto scene = MakeScene(60, true);
  const Reversed rev(*scene);
  const DetectorInput& input2 = rev.input;
  const SyntheticErrorOptions o = SyntheticErrorPreset("rtm_coco", "ideal");
  const Observations2D a = SyntheticErrorDetector(o).Detect(scene->input);
  const Observations2D b = SyntheticErrorDetector(o).Detect(input2);
  for (int t = 0; t < 60; ++t)
    for (int c = 0; c < 8; ++c)
      for (int j = 0; j < 28; ++j) {
        const Detection2D& x = a.at(t, c, j);
        const Detection2D& y = b.at(t, 7 - c, j);
        ASSERT_EQ(x.IsMissing(), y.IsMissing());
        if (x.IsMissing()) continue;
        EXPECT_NEAR(x.u, y.u, 1e-9);
        EXPECT_NEAR(x.v, y.v, 1e-9);
        EXPECT_NEAR(x.confidence, y.confidence, 1e-9);
      }
}

TEST(SyntheticError, InvisiblePointsAreMissing) {
  auto scene = MakeScene(10);
  // Frame 0: keypoint 0 behind camera 0 (1 m behind its centre); frame 1:
  // keypoint 1 unknown (NaN).
  const Camera& cam0 = scene->rig.rig[0];
  const Eigen::Vector3d behind =
      cam0.CenterInWorld() - cam0.cam_from_world().R().row(2).transpose() * 1.0;
  scene->gt.keypoints_in_world.at(0, 0) = behind;
  scene->gt.keypoints_in_world.at(1, 1) = Eigen::Vector3d(NAN, NAN, NAN);
  SyntheticErrorOptions o = Ideal();
  o.dropout_rate = 0;
  const SyntheticDetections d = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  const Detection2D& x = d.observations.at(0, 0, 0);
  EXPECT_TRUE(std::isnan(x.u) && std::isnan(x.v));
  EXPECT_EQ(x.confidence, 0);
  EXPECT_EQ(d.kind[Index(*scene, 0, 0, 0)], DetectionKind::kMissing);
  for (int c = 0; c < 8; ++c) EXPECT_TRUE(d.observations.at(1, c, 1).IsMissing());
  // Points outside an image (the shoulder is outside some views) are missing
  // there and only there.
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p = scene->gt.keypoints_in_world.at(2, 2);
    const Camera& cam = scene->rig.rig[c];
    const bool visible = cam.InFront(p) && cam.InImage(cam.Project(p));
    EXPECT_EQ(!d.observations.at(2, c, 2).IsMissing(), visible) << c;
  }
  EXPECT_NO_THROW(d.observations.Validate("synthetic"));
}

TEST(SyntheticErrorOptions, PresetThenExplicitKeysWin) {
  ConfigNode node = ConfigNode::Map(SourceMark{"exp.yaml", 5, 3});
  // The explicit key comes before `preset` in the file and still wins.
  node.Set("epe_px", ConfigNode::Scalar("12"));
  node.Set("name", ConfigNode::Scalar("my_halpe"));
  node.Set("plugin", ConfigNode::Scalar("synthetic_error"));
  node.Set("preset", ConfigNode::Scalar("halpe"));
  const SyntheticErrorOptions o = SyntheticErrorOptionsFromConfig(node);
  EXPECT_EQ(o.preset, "halpe");
  EXPECT_EQ(o.epe_px, 12);
  EXPECT_EQ(o.outlier_rate, SyntheticErrorPreset("halpe", "ideal").outlier_rate);
  // The world of the config: realistic without a key.
  EXPECT_EQ(o.world, "realistic");
  EXPECT_TRUE(o.surface_bias);
  EXPECT_EQ(o.confidence_offset, SyntheticErrorPreset("halpe").confidence_offset);
  // No preset key: rtm_hand5 in the realistic world, which is also the
  // struct's default.
  const SyntheticErrorOptions d = SyntheticErrorOptionsFromConfig(ConfigNode::Map());
  EXPECT_EQ(d.preset, "rtm_hand5");
  EXPECT_EQ(d.epe_px, 5.06);
  EXPECT_EQ(SyntheticErrorOptions::Fields().Dump(SyntheticErrorPreset("rtm_hand5")).ToYaml(),
            SyntheticErrorOptions::Fields().Dump(SyntheticErrorOptions()).ToYaml());
  // world: ideal gives the first version's model: no realism factors and
  // the preset's error-ranking confidence; explicit keys still win.
  node.Set("world", ConfigNode::Scalar("ideal"));
  node.Set("swap_duration_s", ConfigNode::Scalar("0.2"));
  const SyntheticErrorOptions i = SyntheticErrorOptionsFromConfig(node);
  EXPECT_EQ(i.world, "ideal");
  EXPECT_FALSE(i.surface_bias);
  EXPECT_EQ(i.burst_rate, 0);
  EXPECT_EQ(i.failure_logit_drop, 0);
  EXPECT_EQ(i.confidence_offset, 2.0);  // halpe's
  EXPECT_EQ(i.confidence_slope, 2);
  EXPECT_EQ(i.occluded_logit_drop, 1.5);
  EXPECT_EQ(i.swap_duration_s, 0.2);
  EXPECT_EQ(i.epe_px, 12);
  node.Set("world", ConfigNode::Scalar("dream"));
  EXPECT_THAT(hb::testing::ErrorOf([&] { SyntheticErrorOptionsFromConfig(node); }),
              HasSubstr("key 'world': Unknown synthetic_error world 'dream'. Known: ideal, realistic"));
  // Table I numbers.
  EXPECT_EQ(SyntheticErrorPreset("rtm_coco", "ideal").epe_px, 4.51);
  EXPECT_EQ(SyntheticErrorPreset("freihand", "ideal").epe_px, 3.27);
  EXPECT_EQ(SyntheticErrorPreset("hrnet_onehand10k", "ideal").epe_px, 23.88);
}

TEST(SyntheticErrorOptions, BadInputGivesClearErrors) {
  SyntheticErrorOptions o = Ideal();
  o.epe_px = 0;
  try {
    o.Check();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "SyntheticErrorOptions::epe_px = 0. Violated constraint: epe_px > 0");
  }
  o = Ideal();
  o.outlier_rate = 1.5;
  try {
    SyntheticErrorDetector det(o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "SyntheticErrorOptions::outlier_rate = 1.5. Violated constraint: 0 <= "
                 "outlier_rate <= 1");
  }
  o.outlier_rate = -0.1;
  EXPECT_THROW(o.Check(), Error);
  o = Ideal();
  o.dof = 2;
  EXPECT_THROW(o.Check(), Error);
  try {
    SyntheticErrorPreset("rtm_hand6", "ideal");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "Unknown synthetic_error preset 'rtm_hand6'. Did you mean 'rtm_hand5'? Known: "
                 "freihand, halpe, hrnet_onehand10k, rtm_coco, rtm_hand5");
  }
  ConfigNode node = ConfigNode::Map(SourceMark{"exp.yaml", 5, 3});
  node.Set("preset", ConfigNode::Scalar("hrnet", SourceMark{"exp.yaml", 6, 13}));
  try {
    SyntheticErrorOptionsFromConfig(node);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("exp.yaml:6"));
    EXPECT_THAT(e.what(), HasSubstr("Unknown synthetic_error preset 'hrnet'"));
    EXPECT_THAT(e.what(), HasSubstr("hrnet_onehand10k"));
  }
  ConfigNode typo = ConfigNode::Map(SourceMark{"exp.yaml", 5, 3});
  typo.Set("epe", ConfigNode::Scalar("3"), SourceMark{"exp.yaml", 7, 3});
  try {
    SyntheticErrorOptionsFromConfig(typo);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("exp.yaml:7"));
    EXPECT_THAT(e.what(), HasSubstr("unknown key 'epe'"));
  }
}

TEST(SyntheticErrorDetector, BadInputGivesClearErrors) {
  auto scene = MakeScene(10, true);
  const SyntheticErrorDetector det{Ideal()};
  DetectorInput input = scene->input;
  input.ground_truth = nullptr;
  try {
    det.Detect(input);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("needs ground truth"));
  }
  input = scene->input;
  input.num_frames = 11;
  try {
    det.Detect(input);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("ground truth has 10 frames, the trial 11"));
  }
  input = scene->input;
  input.keypoints = &KeypointSet::Builtin("hand_21");
  try {
    det.Detect(input);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("ground truth has 28 keypoints per frame"));
  }
  GroundTruth gt = scene->gt;
  gt.occluded.resize(5);
  input = scene->input;
  input.ground_truth = &gt;
  try {
    det.Detect(input);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("occlusion mask has 5 entries"));
  }
  SyntheticErrorOptions o = Ideal();
  o.difficulty = {1, 2, 3};
  try {
    SyntheticErrorDetector(o).Detect(scene->input);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("difficulty has 3 values"));
  }
  // Outliers alone over the target: the parameters contradict each other.
  o = Ideal();
  o.outlier_rate = 0.9;
  o.epe_px = 2;
  try {
    SyntheticErrorDetector(o).Detect(scene->input);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("outliers, finger swaps and bursts alone give a mean error of"));
    EXPECT_THAT(e.what(), HasSubstr("epe_px = 2 px"));
  }
}

TEST(SyntheticErrorDetector, RegistersWithResolvedEffectiveOptions) {
  DetectorRegistry registry("detector");
  RegisterSyntheticErrorDetector(&registry);
  ConfigNode node = ConfigNode::Map();
  node.Set("plugin", ConfigNode::Scalar("synthetic_error"));
  node.Set("preset", ConfigNode::Scalar("freihand"));
  node.Set("world", ConfigNode::Scalar("ideal"));
  const auto scene = MakeScene(20);
  const std::unique_ptr<Detector> det = registry.Create("synthetic_error", node);
  EXPECT_NEAR(MeasuredEpe(*scene, det->Detect(scene->input)), 3.27, 1e-9);
  const ConfigNode effective = registry.Get("synthetic_error").effective(node);
  EXPECT_THAT(effective.ToYaml(), HasSubstr("epe_px: 3.27\n"));
  EXPECT_THAT(effective.ToYaml(), HasSubstr("preset: freihand\n"));
  EXPECT_FALSE(registry.entries()[0].options.empty());
  // In the ideal world the realism factors' keys appear only when they are on.
  for (const char* key : {"surface_bias", "skin_radius_scale", "swap_duration_s", "burst_rate",
                          "burst_duration_s", "burst_offset_segments"})
    EXPECT_EQ(effective.Find(key), nullptr) << key;
  ConfigNode on = node;
  on.Set("surface_bias", ConfigNode::Scalar("true"));
  on.Set("swap_duration_s", ConfigNode::Scalar("0.2"));
  on.Set("burst_rate", ConfigNode::Scalar("0.01"));
  const ConfigNode effective_on = registry.Get("synthetic_error").effective(on);
  for (const char* key : {"surface_bias", "skin_radius_scale", "swap_duration_s", "burst_rate",
                          "burst_duration_s", "burst_offset_segments"})
    EXPECT_NE(effective_on.Find(key), nullptr) << key;
  // Read back, the effective config gives the same options, in either world
  // and with a realism factor switched off explicitly in the realistic one.
  ConfigNode realistic = node;
  realistic.Set("world", ConfigNode::Scalar("realistic"));
  ConfigNode realistic_off = realistic;
  realistic_off.Set("surface_bias", ConfigNode::Scalar("false"));
  realistic_off.Set("burst_rate", ConfigNode::Scalar("0"));
  for (const ConfigNode& n : {node, on, realistic, realistic_off}) {
    const ConfigNode e = registry.Get("synthetic_error").effective(n);
    EXPECT_EQ(SyntheticErrorOptions::Fields().Dump(SyntheticErrorOptionsFromConfig(e)).ToYaml(),
              SyntheticErrorOptions::Fields().Dump(SyntheticErrorOptionsFromConfig(n)).ToYaml())
        << n.ToYaml();
  }
}

// ---------------------------------------------------------------------------
// Surface labelling, persistent swaps, bursts (docs/synthetic.md "Surface
// labelling" and "Temporally structured failures").
// ---------------------------------------------------------------------------

// A 1000 x 1000 pinhole camera at `eye` looking at `target`.
Camera LookAt(const std::string& name, const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d(0, 0, 1));
  if (x.norm() < 1e-6) x = z.cross(Eigen::Vector3d(0, 1, 0));
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = z.transpose();
  return Camera(name, 1000, 1000, LensModel(), {1000, 1000, 499.5, 499.5},
                RigidTransform::FromRotationMatrix(R, -R * eye));
}

// The unit mean of the unit directions a->b over `segments` (keypoint names).
Eigen::Vector3d MeanDirection(const Points3D& p, int t,
                              const std::vector<std::pair<const char*, const char*>>& segments) {
  const KeypointSet& kp = KeypointSet::ArmHand28();
  Eigen::Vector3d sum(0, 0, 0);
  for (const auto& [a, b] : segments)
    sum += (p.at(t, kp.IndexOf(b)) - p.at(t, kp.IndexOf(a))).normalized();
  return sum.normalized();
}

TEST(SurfaceBias, OppositeCamerasSeeTheJointTwoSkinRadiiApartPerpendicularToTheBone) {
  auto scene = MakeScene(1);
  const KeypointSet& kp = KeypointSet::ArmHand28();
  const int pip = kp.IndexOf("index_pip");
  const Eigen::Vector3d p = scene->gt.keypoints_in_world.at(0, pip);
  const Eigen::Vector3d d =
      MeanDirection(scene->gt.keypoints_in_world, 0, {{"index_mcp", "index_pip"},
                                                      {"index_pip", "index_dip"}});
  // Two cameras on opposite sides of the finger, on a line perpendicular to
  // the bone at the PIP.
  const Eigen::Vector3d e = d.cross(Eigen::Vector3d(0, 0, 1)).normalized();
  const Rig rig({LookAt("a", p + 0.6 * e, p), LookAt("b", p - 0.6 * e, p)});
  scene->input.rig = &rig;
  SyntheticErrorOptions o = NoiseOnly();
  o.surface_bias = true;
  const double r = DefaultSkinRadius("index_pip");
  EXPECT_EQ(r, 0.010);
  auto labelled = [&](const SyntheticDetections& det, int c) {
    return det.labelled_in_world[static_cast<size_t>(c) * 28 + pip];
  };
  SyntheticDetections det = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  // Each camera labels the skin facing it: r from the centre, along +-e.
  EXPECT_NEAR((labelled(det, 0) - (p + r * e)).norm(), 0, 1e-12);
  EXPECT_NEAR((labelled(det, 1) - (p - r * e)).norm(), 0, 1e-12);
  EXPECT_NEAR((labelled(det, 0) - labelled(det, 1)).norm(), 2 * r, 1e-12);
  // The subject's hand scale and skin_radius_scale multiply the radius.
  scene->gt.scale_group_names = {"fingers", "hand"};
  scene->gt.scales = {0.9, 1.2};
  o.skin_radius_scale = 0.5;
  det = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  EXPECT_NEAR((labelled(det, 0) - labelled(det, 1)).norm(), 2 * r * 1.2 * 0.5, 1e-12);
  // Off: every labelled point is the joint centre and both errors agree.
  o.surface_bias = false;
  det = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  EXPECT_EQ(labelled(det, 0), p);
  EXPECT_EQ(labelled(det, 1), p);
  for (size_t i = 0; i < det.error_px.size(); ++i)
    if (!std::isnan(det.error_px[i])) {
      EXPECT_EQ(det.error_px[i], det.error_to_centre_px[i]);
    }
}

TEST(SurfaceBias, EveryCameraLabelsASkinPointPerpendicularToTheBone) {
  const auto scene = MakeScene(30);
  SyntheticErrorOptions o = NoiseOnly();
  o.surface_bias = true;
  const SyntheticDetections det = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  const KeypointSet& kp = KeypointSet::ArmHand28();
  const Points3D& P = scene->gt.keypoints_in_world;
  // Each biased joint with its bone segments (as docs/synthetic.md lists them).
  const std::vector<std::pair<const char*, std::vector<std::pair<const char*, const char*>>>>
      joints = {{"wrist", {{"wrist", "middle_mcp"}}},
                {"thumb_cmc", {{"thumb_cmc", "thumb_mcp"}}},
                {"thumb_mcp", {{"thumb_cmc", "thumb_mcp"}, {"thumb_mcp", "thumb_ip"}}},
                {"index_mcp", {{"wrist", "index_mcp"}, {"index_mcp", "index_pip"}}},
                {"middle_pip", {{"middle_mcp", "middle_pip"}, {"middle_pip", "middle_dip"}}},
                {"little_dip", {{"little_pip", "little_dip"}, {"little_dip", "little_tip"}}}};
  int checked = 0;
  for (int t = 0; t < 30; ++t)
    for (int c = 0; c < 8; ++c) {
      for (const auto& [name, segments] : joints) {
        const int j = kp.IndexOf(name);
        const size_t i = Index(*scene, t, c, j);
        if (det.kind[i] == DetectionKind::kMissing) continue;
        const Eigen::Vector3d offset = det.labelled_in_world[i] - P.at(t, j);
        const Eigen::Vector3d d = MeanDirection(P, t, segments);
        EXPECT_NEAR(offset.norm(), DefaultSkinRadius(name), 1e-12) << name;
        EXPECT_NEAR(offset.dot(d), 0, 1e-12) << name;
        // Towards the camera: the labelled point is nearer to it.
        const Eigen::Vector3d eye = scene->rig.rig[c].CenterInWorld();
        EXPECT_LT((det.labelled_in_world[i] - eye).norm(), (P.at(t, j) - eye).norm()) << name;
        ++checked;
      }
      // Arm points are landmarks already: labelled where they are.
      for (const char* arm : {"sternum", "shoulder", "elbow_lateral", "wrist_radial"}) {
        const size_t i = Index(*scene, t, c, kp.IndexOf(arm));
        if (det.kind[i] != DetectionKind::kMissing) {
          EXPECT_EQ(det.labelled_in_world[i], P.at(t, kp.IndexOf(arm)));
        }
      }
    }
  EXPECT_GT(checked, 1000);
}

TEST(SurfaceBias, AFingertipSeenFromTheSideIsLabelledAtItsEnd) {
  auto scene = MakeScene(1);
  const KeypointSet& kp = KeypointSet::ArmHand28();
  const int tip = kp.IndexOf("middle_tip");
  const Eigen::Vector3d p = scene->gt.keypoints_in_world.at(0, tip);
  const Eigen::Vector3d d =
      MeanDirection(scene->gt.keypoints_in_world, 0, {{"middle_dip", "middle_tip"}});
  const Eigen::Vector3d e = d.cross(Eigen::Vector3d(0, 0, 1)).normalized();
  const double r = DefaultSkinRadius("middle_tip");
  // Side view: the cap's outline ends at the tip. Oblique view (45 deg from
  // the distal direction): the outline's end moves back and towards the
  // camera, staying on the cap (r from its centre p - r d).
  const Eigen::Vector3d o_cap = p - r * d;
  const Eigen::Vector3d oblique = (d + e).normalized();
  const Rig rig(
      {LookAt("side", o_cap + 0.6 * e, o_cap), LookAt("oblique", o_cap + 0.6 * oblique, o_cap)});
  scene->input.rig = &rig;
  SyntheticErrorOptions o = NoiseOnly();
  o.surface_bias = true;
  const SyntheticDetections det = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  EXPECT_NEAR((det.labelled_in_world[tip] - p).norm(), 0, 1e-12);
  const Eigen::Vector3d x = det.labelled_in_world[28 + tip];
  EXPECT_NEAR((x - o_cap).norm(), r, 1e-12);
  // Its direction from the cap's centre is perpendicular to the line of sight.
  EXPECT_NEAR((x - o_cap).dot(oblique), 0, 1e-12);
  EXPECT_GT((x - p).norm(), 0.5 * r);
}

TEST(SurfaceBias, EpeIsMeasuredAgainstTheLabelledPoint) {
  const auto scene = MakeScene(150, /*occlusion=*/true);
  SyntheticErrorOptions o = Ideal();  // rtm_hand5
  o.surface_bias = true;
  const SyntheticDetections d = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  // Recomputed from the observations and the projected labelled points.
  double sum = 0, sum_centre = 0;
  size_t n = 0;
  for (int t = 0; t < 150; ++t)
    for (int c = 0; c < 8; ++c)
      for (int j = 0; j < 28; ++j) {
        const Detection2D& x = d.observations.at(t, c, j);
        if (x.IsMissing()) continue;
        const size_t i = Index(*scene, t, c, j);
        const Eigen::Vector2d q(x.u, x.v);
        sum += (q - scene->rig.rig[c].Project(d.labelled_in_world[i])).norm();
        sum_centre += (q - scene->rig.rig[c].Project(scene->gt.keypoints_in_world.at(t, j))).norm();
        EXPECT_NEAR(d.error_to_centre_px[i],
                    (q - scene->rig.rig[c].Project(scene->gt.keypoints_in_world.at(t, j))).norm(),
                    1e-9);
        ++n;
      }
  EXPECT_NEAR(sum / n, o.epe_px, 1e-9 * o.epe_px);
  EXPECT_NEAR(d.measured_epe_px, o.epe_px, 1e-9 * o.epe_px);
  // Against the joint centres the same detections are worse.
  EXPECT_GT(sum_centre / n, sum / n + 0.2);
}

// Whether a thumb_tip detection is swapped, per (camera, frame), for the
// cameras that see the thumb and index tips in every frame (there the
// thumb-index chain alone decides: that pair is tried first).
std::vector<std::vector<int>> ThumbSwapSeries(const Scene& s, const SyntheticDetections& d) {
  const KeypointSet& kp = KeypointSet::ArmHand28();
  const int thumb = kp.IndexOf("thumb_tip"), index = kp.IndexOf("index_tip");
  const int T = d.observations.num_frames();
  std::vector<std::vector<int>> series;
  for (int c = 0; c < 8; ++c) {
    std::vector<int> x(T);
    bool complete = true;
    for (int t = 0; t < T && complete; ++t) {
      complete = d.kind[Index(s, t, c, thumb)] != DetectionKind::kMissing &&
                 d.kind[Index(s, t, c, index)] != DetectionKind::kMissing;
      x[t] = d.kind[Index(s, t, c, thumb)] == DetectionKind::kSwapped;
    }
    if (complete) series.push_back(x);
  }
  return series;
}

struct RunStats {
  double share = 0, mean_run = 0, lag1 = 0;
  int runs = 0;
};

RunStats Runs(const std::vector<std::vector<int>>& series) {
  RunStats r;
  double ones = 0, n = 0, sum_run = 0;
  double num = 0, den = 0;
  std::vector<double> all;
  for (const auto& x : series)
    for (int v : x) all.push_back(v);
  const double mean = Mean(all);
  for (const auto& x : series) {
    int run = 0;
    for (size_t t = 0; t < x.size(); ++t) {
      ones += x[t];
      ++n;
      den += (x[t] - mean) * (x[t] - mean);
      if (t + 1 < x.size()) num += (x[t] - mean) * (x[t + 1] - mean);
      if (x[t]) ++run;
      if (run > 0 && (!x[t] || t + 1 == x.size())) {
        sum_run += run;
        ++r.runs;
        run = 0;
      }
    }
  }
  r.share = ones / n;
  r.mean_run = r.runs ? sum_run / r.runs : 0;
  r.lag1 = num / den;
  return r;
}

TEST(PersistentSwaps, ShareAndEpisodeLengthMatchTheOptions) {
  const auto scene = MakeScene(6000);
  SyntheticErrorOptions o = NoiseOnly();
  o.swap_rate = 0.05;
  o.swap_duration_s = 0.5;  // 15 frames at 30 fps
  const RunStats r =
      Runs(ThumbSwapSeries(*scene, SyntheticErrorDetector(o).DetectWithDetails(scene->input)));
  ASSERT_GT(r.runs, 60);
  // ~100 episodes per series of 6000 frames x ~5 series: the share's sd is
  // about 0.004 and the mean run's about 1 frame; 4 sd bounds.
  EXPECT_NEAR(r.share, 0.05, 0.016);
  EXPECT_NEAR(r.mean_run, 15, 4);
  // Lag-1 autocorrelation of a two-state chain: 1 - P(enter) - P(leave).
  EXPECT_NEAR(r.lag1, 1 - 0.05 / (0.95 * 15) - 1.0 / 15, 0.03);
  // swap_duration_s = 0: independent frames.
  o.swap_duration_s = 0;
  const RunStats w =
      Runs(ThumbSwapSeries(*scene, SyntheticErrorDetector(o).DetectWithDetails(scene->input)));
  EXPECT_NEAR(w.share, 0.05, 0.01);
  EXPECT_NEAR(w.lag1, 0, 0.03);
  EXPECT_NEAR(w.mean_run, 1 / 0.95, 0.1);
}

// The ring finger's four points occluded in every camera on frames
// [0, 600), [1200, 1800), [2400, 3000); nothing else occluded.
std::unique_ptr<Scene> MakeRingOccludedScene() {
  auto scene = MakeScene(3000);
  const KeypointSet& kp = KeypointSet::ArmHand28();
  scene->gt.occluded.assign(static_cast<size_t>(3000) * 8 * 28, 0);
  for (int t = 0; t < 3000; ++t)
    if ((t / 600) % 2 == 0)
      for (int c = 0; c < 8; ++c)
        for (const char* j : {"ring_mcp", "ring_pip", "ring_dip", "ring_tip"})
          scene->gt.occluded[Index(*scene, t, c, kp.IndexOf(j))] = 1;
  return scene;
}

TEST(Bursts, OccurOnlyOnOccludedPointsPersistAndAreConfident) {
  const auto scene = MakeRingOccludedScene();
  const KeypointSet& kp = KeypointSet::ArmHand28();
  SyntheticErrorOptions o = NoiseOnly();
  o.burst_rate = 0.02;
  o.burst_duration_s = 0.5;  // 15 frames
  const SyntheticDetections d = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  std::vector<double> burst_conf, burst_err, clear_conf, occluded_conf;
  for (size_t i = 0; i < d.kind.size(); ++i) {
    const int j = static_cast<int>(i % 28);
    const bool ring = kp.Name(j).rfind("ring_", 0) == 0;
    if (d.kind[i] == DetectionKind::kBurst) {
      ASSERT_TRUE(ring) << kp.Name(j);
      ASSERT_EQ(scene->gt.occluded[i], 1);
      burst_conf.push_back(d.observations.data()[i].confidence);
      burst_err.push_back(d.error_px[i]);
    } else if (ring && d.kind[i] == DetectionKind::kInlier) {
      (scene->gt.occluded[i] ? occluded_conf : clear_conf)
          .push_back(d.observations.data()[i].confidence);
    }
  }
  ASSERT_GT(burst_conf.size(), 3000u);
  // Confidently wrong: far off, yet as confident as a clear inlier of the
  // same keypoints (same distribution; ~10^4 values, sd of the mean < 0.003).
  EXPECT_GT(Mean(burst_err), 4 * o.epe_px);
  EXPECT_NEAR(Mean(burst_conf), Mean(clear_conf), 0.03);
  EXPECT_GT(Mean(burst_conf), Mean(occluded_conf) + 0.2);
  // Persistence: the ring tip's burst episodes last burst_duration_s on
  // average (~220 episodes: sd of the mean ~1 frame; 3.5 sd).
  std::vector<std::vector<int>> series;
  for (int c = 0; c < 8; ++c) {
    std::vector<int> x(3000);
    for (int t = 0; t < 3000; ++t)
      x[t] = d.kind[Index(*scene, t, c, kp.IndexOf("ring_tip"))] == DetectionKind::kBurst;
    series.push_back(x);
  }
  const RunStats r = Runs(series);
  EXPECT_GT(r.runs, 100);
  EXPECT_NEAR(r.mean_run, 15, 3.5);
  // During an episode the detection moves with the finger: the error vector
  // changes little from frame to frame compared with its size.
  double step = 0, size = 0;
  for (int c = 0; c < 8; ++c)
    for (int t = 0; t + 1 < 3000; ++t) {
      const size_t a = Index(*scene, t, c, kp.IndexOf("ring_tip"));
      const size_t b = Index(*scene, t + 1, c, kp.IndexOf("ring_tip"));
      if (d.kind[a] != DetectionKind::kBurst || d.kind[b] != DetectionKind::kBurst) continue;
      const Camera& cam = scene->rig.rig[c];
      const Eigen::Vector2d ea =
          Eigen::Vector2d(d.observations.data()[a].u, d.observations.data()[a].v) -
          cam.Project(d.labelled_in_world[a]);
      const Eigen::Vector2d eb =
          Eigen::Vector2d(d.observations.data()[b].u, d.observations.data()[b].v) -
          cam.Project(d.labelled_in_world[b]);
      step += (eb - ea).norm();
      size += ea.norm();
    }
  EXPECT_LT(step, 0.25 * size);
  // The bursts count in the measured EPE, which still hits the target.
  EXPECT_NEAR(MeasuredEpe(*scene, d.observations), o.epe_px, 1e-9 * o.epe_px);
  // No occlusion, no bursts.
  auto clear = MakeScene(300);
  const SyntheticDetections none = SyntheticErrorDetector(o).DetectWithDetails(clear->input);
  EXPECT_EQ(std::count(none.kind.begin(), none.kind.end(), DetectionKind::kBurst), 0);
}

// Every new option on.
SyntheticErrorOptions EverythingOn() {
  SyntheticErrorOptions o = SyntheticErrorPreset("rtm_coco", "ideal");
  o.surface_bias = true;
  o.swap_rate = 0.02;
  o.swap_duration_s = 0.3;
  o.burst_rate = 0.03;
  o.burst_duration_s = 0.3;
  return o;
}

TEST(SyntheticError, EverythingOnIsBitIdenticalForASeedAndIndependentOfCameraOrder) {
  const auto scene = MakeScene(60, true);
  const SyntheticErrorOptions o = EverythingOn();
  const SyntheticDetections a = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  const SyntheticDetections b = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  ASSERT_EQ(a.observations.data().size(), b.observations.data().size());
  EXPECT_EQ(std::memcmp(a.observations.data().data(), b.observations.data().data(),
                        a.observations.data().size() * sizeof(Detection2D)),
            0);
  EXPECT_EQ(Fingerprint(a), Fingerprint(b));
  for (DetectionKind k : {DetectionKind::kSwapped, DetectionKind::kBurst})
    EXPECT_GT(std::count(a.kind.begin(), a.kind.end(), k), 20);
  // The reversed rig (and mask): the same camera gets the same detections.
  const Reversed rev(*scene);
  const DetectorInput& input2 = rev.input;
  const SyntheticDetections r = SyntheticErrorDetector(o).DetectWithDetails(input2);
  for (int t = 0; t < 60; ++t)
    for (int c = 0; c < 8; ++c)
      for (int j = 0; j < 28; ++j) {
        const Detection2D& x = a.observations.at(t, c, j);
        const Detection2D& y = r.observations.at(t, 7 - c, j);
        ASSERT_EQ(a.kind[Index(*scene, t, c, j)], r.kind[Index(*scene, t, 7 - c, j)]);
        if (x.IsMissing()) continue;
        EXPECT_NEAR(x.u, y.u, 1e-9);
        EXPECT_NEAR(x.v, y.v, 1e-9);
        EXPECT_NEAR(x.confidence, y.confidence, 1e-9);
      }
}

TEST(SyntheticError, ChangingANewRateDoesNotReshuffleTheOtherDraws) {
  const auto scene = MakeScene(100, true);
  const SyntheticErrorOptions o = EverythingOn();
  const SyntheticDetections a = SyntheticErrorDetector(o).DetectWithDetails(scene->input);
  for (int change = 0; change < 2; ++change) {
    SyntheticErrorOptions o2 = o;
    if (change == 0) o2.burst_rate = 0.06;
    if (change == 1) o2.swap_duration_s = 0.6;
    const SyntheticDetections b = SyntheticErrorDetector(o2).DetectWithDetails(scene->input);
    int compared = 0;
    for (int t = 0; t < 100; ++t)
      for (int c = 0; c < 8; ++c)
        for (int j = 0; j < 28; ++j) {
          const size_t i = Index(*scene, t, c, j);
          // Dropouts come from their own stream (and bursts leave them; swaps
          // carry them to the neighbouring digit, so only with the same swaps).
          if (change == 0) {
            ASSERT_EQ(a.kind[i] == DetectionKind::kDropped, b.kind[i] == DetectionKind::kDropped);
          }
          if (a.kind[i] != DetectionKind::kInlier || b.kind[i] != DetectionKind::kInlier) continue;
          // An inlier in both: the same noise draw, up to the re-solved scale.
          const Eigen::Vector2d q = scene->rig.rig[c].Project(a.labelled_in_world[i]);
          const Detection2D& x = a.observations.at(t, c, j);
          const Detection2D& y = b.observations.at(t, c, j);
          const Eigen::Vector2d na = (Eigen::Vector2d(x.u, x.v) - q) / a.noise_scale;
          const Eigen::Vector2d nb = (Eigen::Vector2d(y.u, y.v) - q) / b.noise_scale;
          EXPECT_NEAR((na - nb).norm(), 0, 1e-6 * (1 + na.norm())) << change;
          ++compared;
        }
    EXPECT_GT(compared, 10000) << change;
  }
  // Bursts depend on their own stream and the occlusion only: changing the
  // swap episodes leaves every burst where it was.
  SyntheticErrorOptions o3 = o;
  o3.swap_rate = 0;
  const SyntheticDetections c = SyntheticErrorDetector(o3).DetectWithDetails(scene->input);
  for (size_t i = 0; i < a.kind.size(); ++i)
    ASSERT_EQ(a.kind[i] == DetectionKind::kBurst, c.kind[i] == DetectionKind::kBurst) << i;
}

TEST(SyntheticErrorOptions, NewOptionsGiveClearErrors) {
  SyntheticErrorOptions o = Ideal();
  o.skin_radius_scale = -1;
  try {
    o.Check();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "SyntheticErrorOptions::skin_radius_scale = -1. Violated constraint: "
                 "skin_radius_scale >= 0");
  }
  o = Ideal();
  o.burst_rate = 1.5;
  EXPECT_THROW(o.Check(), Error);
  o = Ideal();
  o.swap_duration_s = -0.1;
  EXPECT_THROW(o.Check(), Error);
  o = Ideal();
  o.burst_offset_segments = 0;
  EXPECT_THROW(o.Check(), Error);
  // A chain cannot keep 60% of frames swapped with episodes under 1.5 frames.
  const auto scene = MakeScene(10);
  o = NoiseOnly();
  o.swap_rate = 0.6;
  o.swap_duration_s = 0.03;  // 0.9 frames at 30 fps
  o.epe_px = 500;
  try {
    SyntheticErrorDetector(o).Detect(scene->input);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("swap_duration_s = 0.03 s is 0.9 frames at 30 Hz"));
    EXPECT_THAT(e.what(), HasSubstr("at least 1.5 frames"));
  }
  // From YAML keys, like every other option.
  ConfigNode node = ConfigNode::Map();
  node.Set("surface_bias", ConfigNode::Scalar("true"));
  node.Set("burst_rate", ConfigNode::Scalar("0.01"));
  node.Set("swap_duration_s", ConfigNode::Scalar("0.4"));
  const SyntheticErrorOptions y = SyntheticErrorOptionsFromConfig(node);
  EXPECT_TRUE(y.surface_bias);
  EXPECT_EQ(y.burst_rate, 0.01);
  EXPECT_EQ(y.swap_duration_s, 0.4);
}

// The realistic world against what was measured on real detections
// (OpenPose on the Pose2Sim demo, docs/synthetic.md "Confidence measured on
// real detections"): 44% of gross errors lie in runs of at least 0.083 s, and
// 37% of them have confidence >= 0.5. Here on a synthetic letter-A trial
// with self-occlusion, rtm_hand5 in the realistic world: the failures
// (outliers, swapped and burst detections), runs per (camera, keypoint) of at
// least 3 frames (0.1 s at 30 fps). Measured: 0.43 and 0.37 (the persistent
// swaps alone reach the measured persistence; bursts are off by default).
TEST(RealisticWorld, FailuresPersistAndAreConfidentAsMeasuredOnRealDetections) {
  const std::vector<std::string> names = KeypointSet::Builtin("arm_hand_28").names();
  const MarkerMap map = MarkerMap::FromLists(names, names, {}, "arm_hand_28");
  const KinematicModel model =
      KinematicModel::Load(testing::SourcePath("models/arm_hand_right.xml"), map);
  const SyntheticRig rig = MakeRig(RigPresetOptions());
  double in_long_runs = 0, failures = 0, confident = 0;
  for (int subject = 0; subject < 2; ++subject) {
    SyntheticTrialOptions o;
    o.seed = 7;
    o.subject_index = subject;
    o.motion.duration_s = 10;
    const SyntheticTrial trial = GenerateSyntheticTrial(model, map, rig.rig, o);
    DetectorInput in;
    in.rig = &trial.trial.rig;
    in.keypoints = &trial.trial.keypoints;
    in.ground_truth = &*trial.trial.ground_truth;
    in.num_frames = trial.trial.ground_truth->keypoints_in_world.num_frames();
    in.fps_hz = 30;
    in.seed = 100 + subject;
    const SyntheticDetections d =
        SyntheticErrorDetector(SyntheticErrorPreset("rtm_hand5")).DetectWithDetails(in);
    const int T = in.num_frames, C = static_cast<int>(in.rig->size()), J = 28;
    auto failed = [&](int t, int c, int j) {
      const DetectionKind k = d.kind[(static_cast<size_t>(t) * C + c) * J + j];
      return k == DetectionKind::kOutlier || k == DetectionKind::kSwapped ||
             k == DetectionKind::kBurst;
    };
    for (int c = 0; c < C; ++c)
      for (int j = 0; j < J; ++j)
        for (int t = 0; t < T;) {
          if (!failed(t, c, j)) {
            ++t;
            continue;
          }
          int end = t;
          while (end < T && failed(end, c, j)) {
            confident += d.observations.at(end, c, j).confidence >= 0.5;
            ++end;
          }
          failures += end - t;
          if (end - t >= 3) in_long_runs += end - t;
          t = end;
        }
  }
  const double long_share = in_long_runs / failures, confident_share = confident / failures;
  std::cout << "failures " << failures << ", in runs >= 3 frames " << long_share
            << ", confident " << confident_share << "\n";
  EXPECT_NEAR(long_share, 0.44, 0.1);
  EXPECT_NEAR(confident_share, 0.37, 0.06);
}

}  // namespace
}  // namespace hb
