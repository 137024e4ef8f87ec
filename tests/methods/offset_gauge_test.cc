// The marker-offset gauge of the thumb on the shipped model
// (docs/methods/accuracy.md, "Thumb angles in the letter A"): a constant
// change of a thumb coordinate that every frame shares is reproduced exactly
// by new offsets of the thumb markers when the joints distal to it do not
// move, so that no fit with free per-marker offsets can determine it. The
// offsets are refitted in closed form (markers are linear in the offsets).

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <string>
#include <vector>

#include "core/kinematics.h"
#include "tests/methods/arm_model.h"

namespace hb {
namespace {

constexpr double kDeg = M_PI / 180;

const KinematicModel& ArmModel() { return testing::ShippedArmModel(); }

const std::vector<std::string>& ThumbMarkers() {
  static const std::vector<std::string> names = {"thumb_cmc", "thumb_mcp", "thumb_ip", "thumb_tip"};
  return names;
}

// A letter-A-like motion: the forearm turns from supinated to pronated, the
// elbow and wrist move, the thumb CMC goes from the rest to the letter's
// angles, and the thumb MCP and IP stay at theirs unless `ip_to_deg` differs
// from the IP's start.
std::vector<Eigen::VectorXd> Motion(double ip_to_deg) {
  const KinematicModel& model = ArmModel();
  std::vector<Eigen::VectorXd> frames;
  for (int t = 0; t < 40; ++t) {
    const double s = t / 39.0;
    Eigen::VectorXd q = model.NeutralCoordinates();
    auto set = [&](const char* name, double deg) { q[model.CoordinateIndex(name)] = deg * kDeg; };
    set("elbow_flexion", 80 + 20 * s);
    set("pronation", -70 + 140 * s);
    set("wrist_flexion", 10 * std::sin(3 * s));
    set("thumb_cmc_flexion", 5 - 5 * s);
    set("thumb_cmc_abduction", 20 * s);
    set("thumb_mcp_flexion", 14);
    set("thumb_mcp_abduction", 2);
    set("thumb_ip_flexion", 15 + (ip_to_deg - 15) * s);
    frames.push_back(q);
  }
  return frames;
}

// Offsets of a few millimetres in every direction (the synthetic subjects'
// size: docs/synthetic.md), fixed numbers so that the test is deterministic.
MarkerPoints TrueOffsets() {
  const KinematicModel& model = ArmModel();
  MarkerPoints o = model.ZeroOffsets();
  for (int m = 0; m < model.num_markers(); ++m)
    for (int k = 0; k < 3; ++k) o(m, k) = 0.004 * std::sin(1.7 * m + 2.3 * k + 0.4);
  return o;
}

// Adds `delta_deg` to `coordinate` in every frame, refits the offsets of the
// thumb markers to the markers of the unchanged motion (least squares over
// the frames) and returns the largest remaining marker error, metres.
double MisfitAfterRefit(const std::vector<Eigen::VectorXd>& frames, const std::string& coordinate,
                        double delta_deg) {
  const KinematicModel& model = ArmModel();
  const Eigen::VectorXd scales = Eigen::VectorXd::Constant(model.num_scales(), 0.9);
  const MarkerPoints truth_offsets = TrueOffsets();
  MarkerPoints offsets = truth_offsets;
  std::vector<int> thumb;
  for (const std::string& name : ThumbMarkers()) {
    thumb.push_back(model.MarkerIndex(name));
    offsets.row(thumb.back()).setZero();
  }
  const int c = model.CoordinateIndex(coordinate);
  std::vector<MarkerPoints> targets;
  std::vector<KinematicsResult> changed(frames.size());
  for (size_t t = 0; t < frames.size(); ++t) {
    targets.push_back(model.Markers(frames[t], scales, truth_offsets));
    Eigen::VectorXd q = frames[t];
    q[c] += delta_deg * kDeg;
    model.Evaluate(q, scales, offsets, true, &changed[t]);
  }
  double worst = 0;
  for (int m : thumb) {
    // marker = p0 + R o with R a rotation: the least-squares o is the mean of R^T (y - p0).
    Eigen::Vector3d o = Eigen::Vector3d::Zero();
    for (size_t t = 0; t < frames.size(); ++t)
      o += changed[t].dmarker_doffset[m].transpose() *
           (targets[t].row(m) - changed[t].markers.row(m)).transpose();
    o /= static_cast<double>(frames.size());
    for (size_t t = 0; t < frames.size(); ++t) {
      const Eigen::Vector3d fitted =
          changed[t].markers.row(m).transpose() + changed[t].dmarker_doffset[m] * o;
      worst = std::max(worst, (fitted - targets[t].row(m).transpose()).norm());
    }
  }
  return worst;
}

TEST(ThumbOffsetGauge, HeldThumbJointsAreAbsorbedByTheThumbMarkerOffsets) {
  const std::vector<Eigen::VectorXd> frames = Motion(/*ip_to_deg=*/15);
  // Exact: 15 degrees on any of these leave the thumb markers where they were.
  for (const char* name :
       {"thumb_mcp_flexion", "thumb_mcp_abduction", "thumb_ip_flexion", "thumb_cmc_abduction"})
    EXPECT_LT(MisfitAfterRefit(frames, name, 15), 1e-9) << name;
  // CMC flexion is only nearly a gauge: the CMC abduction's 20 degrees tell it
  // apart, by about a millimetre for 15 degrees (measured 1.2 mm).
  const double cmc = MisfitAfterRefit(frames, "thumb_cmc_flexion", 15);
  EXPECT_GT(cmc, 1e-4);
  EXPECT_LT(cmc, 2e-3);
  // A coordinate above joints that move is not a gauge (measured 2.4 mm).
  EXPECT_GT(MisfitAfterRefit(frames, "wrist_flexion", 15), 1e-3);
}

TEST(ThumbOffsetGauge, AMovingIpSeparatesTheMcpButNeverTheIp) {
  const std::vector<Eigen::VectorXd> frames = Motion(/*ip_to_deg=*/70);
  EXPECT_GT(MisfitAfterRefit(frames, "thumb_mcp_flexion", 15), 2e-3);  // measured 4.1 mm
  // The last joint of the chain stays a gauge however it moves.
  EXPECT_LT(MisfitAfterRefit(frames, "thumb_ip_flexion", 15), 1e-9);
}

}  // namespace
}  // namespace hb
