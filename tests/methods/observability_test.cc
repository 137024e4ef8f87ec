// Tests of the observability analysis (methods/observability.h) on the
// shipped model: which coordinates and scale groups a set of observed markers
// determines, and how strongly.

#include "methods/observability.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "methods/model_fit.h"
#include "tests/methods/arm_model.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;

const KinematicModel& Model() { return testing::ShippedArmModel(); }

using hb::testing::ErrorOf;

// The keypoints of the arm and thorax that a hand detector does not report.
const std::set<std::string>& ArmKeypoints() {
  static const std::set<std::string> k = {"sternum",       "clavicle",     "shoulder",
                                          "elbow_lateral", "elbow_medial", "wrist_radial",
                                          "wrist_ulnar"};
  return k;
}

std::vector<bool> Observed(bool with_arm) {
  std::vector<bool> observed(Model().num_markers(), true);
  for (int m = 0; m < Model().num_markers(); ++m)
    if (!with_arm && ArmKeypoints().count(Model().markers()[m].keypoint)) observed[m] = false;
  return observed;
}

std::set<std::string> UnobservedNames(const Observability& o) {
  std::set<std::string> names;
  for (int c : o.UnobservedCoordinates()) names.insert(Model().coordinates()[c].name);
  for (int g : o.UnobservedScales()) names.insert("scale " + Model().scale_groups()[g].name);
  return names;
}

TEST(Observability, EveryKeypointDeterminesEveryParameter) {
  const Observability o = UnobservedParameters(Model(), Observed(true), {});
  EXPECT_TRUE(UnobservedNames(o).empty()) << ::testing::PrintToString(UnobservedNames(o));
}

// With the 21 hand keypoints only, the arm between the thorax and the hand
// moves the hand rigidly, which the free root reproduces: the arm angles and
// the arm segments' scales are unobserved; the root, the fingers and the hand
// and finger scales are determined. Wrist flexion is determined too: its axis
// (the hand body's origin) lies 5 mm distal of the wrist keypoint (the
// carpus origin, on the deviation axis), so it moves the hand relative to
// the wrist keypoint.
TEST(Observability, HandOnlyKeypointsLeaveTheArmUnobserved) {
  const Observability o = UnobservedParameters(Model(), Observed(false), {});
  const std::set<std::string> expected = {"shoulder_elevation_plane",
                                          "shoulder_elevation",
                                          "shoulder_rotation",
                                          "elbow_flexion",
                                          "pronation",
                                          "wrist_deviation",
                                          "scale humerus",
                                          "scale ulna",
                                          "scale radius"};
  EXPECT_EQ(UnobservedNames(o), expected);
  for (int c = 0; c < 6; ++c) EXPECT_EQ(o.coordinates[c], Determinacy::kDetermined) << c;
}

// A coordinate that moves no observed marker is unobserved: with only the
// thorax markers, every coordinate but the root's.
TEST(Observability, CoordinatesMovingNoObservedMarkerAreUnobserved) {
  std::vector<bool> observed(Model().num_markers(), false);
  for (const char* k : {"sternum", "clavicle", "shoulder"}) observed[Model().MarkerIndex(k)] = true;
  const Observability o = UnobservedParameters(Model(), observed, {});
  for (int c = 0; c < Model().num_coordinates(); ++c)
    EXPECT_EQ(o.coordinates[c] == Determinacy::kUnobserved, c >= 6)
        << Model().coordinates()[c].name;
  for (Determinacy d : o.scales) EXPECT_EQ(d, Determinacy::kUnobserved);
}

// A generic pose of the shipped model: every limited coordinate at 40% of
// its range.
CoordinateTrajectory GenericPoses(int frames) {
  const Eigen::VectorXd neutral = Model().NeutralCoordinates();
  CoordinateTrajectory q(frames, Model().num_coordinates());
  for (int t = 0; t < frames; ++t)
    for (int c = 0; c < Model().num_coordinates(); ++c) {
      const Coordinate& co = Model().coordinates()[c];
      q(t, c) = co.limited ? co.lower + (0.35 + 0.01 * t) * (co.upper - co.lower) : neutral[c];
    }
  return q;
}

TEST(Observability, StrengthScalesWithTheNoiseModelAndVifIsAtLeastOne) {
  const int T = 5, M = Model().num_markers();
  const Observability gauge = UnobservedParameters(Model(), Observed(true), {});
  const std::vector<PointStatus> status(T, PointStatus::kValid);
  const std::vector<bool> seen(static_cast<size_t>(T) * M, true);
  ObservabilityOptions options;
  options.marker_sigma_m = 0.002;
  options.offset_sigma_m = 0.003;
  const Observability a =
      AnalyzeObservability(Model(), gauge, GenericPoses(T), status, Model().UnitScales(),
                           Model().ZeroOffsets(), seen, options);
  // Doubling both the marker noise and the offset prior doubles every std
  // and leaves every VIF as it was (the information scales by 1/4).
  options.marker_sigma_m = 0.004;
  options.offset_sigma_m = 0.006;
  const Observability b =
      AnalyzeObservability(Model(), gauge, GenericPoses(T), status, Model().UnitScales(),
                           Model().ZeroOffsets(), seen, options);
  for (int c = 0; c < Model().num_coordinates(); ++c) {
    ASSERT_TRUE(std::isfinite(a.coordinate_std[c])) << Model().coordinates()[c].name;
    EXPECT_NEAR(b.coordinate_std[c], 2 * a.coordinate_std[c], 1e-6 * a.coordinate_std[c]);
    EXPECT_GE(a.coordinate_vif[c], 1 - 1e-9);
    EXPECT_NEAR(a.coordinate_vif[c], b.coordinate_vif[c], 1e-6 * a.coordinate_vif[c]);
    const bool angle = Model().coordinates()[c].unit == CoordinateUnit::kRadian;
    EXPECT_EQ(a.coordinates[c] == Determinacy::kWeak,
              angle && a.coordinate_std[c] * 180 / M_PI > options.weak_std_deg);
  }
  for (int g = 0; g < Model().num_scales(); ++g) {
    ASSERT_TRUE(std::isfinite(a.scale_std[g]));
    EXPECT_GE(a.scale_vif[g], 1 - 1e-9);
  }
}

// One marker on a single hinge's far segment, its offset known (a prior of
// 1 nm), no other parameter: the posterior std of that angle is
// sigma / (lever arm), the textbook one-parameter case.
TEST(Observability, SingleHingeStdIsSigmaOverLeverArm) {
  const int T = 1, M = Model().num_markers();
  const int dip = Model().CoordinateIndex("index_dip_flexion");
  Observability gauge = UnobservedParameters(Model(), Observed(true), {});
  for (int c = 0; c < Model().num_coordinates(); ++c)
    if (c != dip) gauge.coordinates[c] = Determinacy::kUnobserved;
  for (Determinacy& d : gauge.scales) d = Determinacy::kUnobserved;
  std::vector<bool> seen(static_cast<size_t>(T) * M, false);
  seen[Model().MarkerIndex("index_tip")] = true;
  ObservabilityOptions options;
  options.marker_sigma_m = 0.003;
  options.offset_sigma_m = 1e-9;
  const Observability o =
      AnalyzeObservability(Model(), gauge, GenericPoses(T), {PointStatus::kValid},
                           Model().UnitScales(), Model().ZeroOffsets(), seen, options);
  // Lever arm: distance of the tip from the DIP axis (the tip site lies on
  // the distal segment, 18.3 mm from the joint, perpendicular to the axis).
  EXPECT_NEAR(o.coordinate_std[dip], 0.003 / 0.0183, 1e-6);
  EXPECT_NEAR(o.coordinate_vif[dip], 1, 1e-6);
}

// A constant error of a joint that does not move is imitated by new offsets
// of the markers distal to it (docs/methods/accuracy.md, the thumb in the
// letter A): with the thumb still, its MCP flexion is weak; when the thumb's
// MCP and IP move over the trial, far less so.
TEST(Observability, AStillJointTradesWithTheMarkerOffsets) {
  const int T = 30, M = Model().num_markers();
  const Observability gauge = UnobservedParameters(Model(), Observed(true), {});
  const int mcp = Model().CoordinateIndex("thumb_mcp_flexion");
  const int ip = Model().CoordinateIndex("thumb_ip_flexion");
  CoordinateTrajectory still = GenericPoses(T), moving = GenericPoses(T);
  for (int t = 0; t < T; ++t) {
    still(t, mcp) = still(0, mcp);
    still(t, ip) = still(0, ip);
    const double s = std::sin(2 * M_PI * t / T);
    moving(t, mcp) = 20 * M_PI / 180 + 0.5 * s;  // 20 deg +- 29 deg, inside [-10, 50]
    moving(t, ip) = 30 * M_PI / 180 + 0.6 * std::cos(2 * M_PI * t / T);
  }
  const std::vector<PointStatus> status(T, PointStatus::kValid);
  const std::vector<bool> seen(static_cast<size_t>(T) * M, true);
  const Observability a = AnalyzeObservability(Model(), gauge, still, status, Model().UnitScales(),
                                               Model().ZeroOffsets(), seen, {});
  const Observability b = AnalyzeObservability(Model(), gauge, moving, status, Model().UnitScales(),
                                               Model().ZeroOffsets(), seen, {});
  EXPECT_EQ(a.coordinates[mcp], Determinacy::kWeak) << a.coordinate_std[mcp] * 180 / M_PI;
  EXPECT_LT(b.coordinate_vif[mcp], a.coordinate_vif[mcp] / 3);
  EXPECT_LT(b.coordinate_std[mcp], a.coordinate_std[mcp]);
}

TEST(Observability, RejectsWrongSizes) {
  EXPECT_THAT(ErrorOf([] {
                UnobservedParameters(Model(), {true, false}, {});
              }),
              HasSubstr("2 observed flags for 28 markers"));
  const Observability gauge = UnobservedParameters(Model(), Observed(true), {});
  EXPECT_THAT(ErrorOf([&] {
                AnalyzeObservability(Model(), gauge, GenericPoses(2), {PointStatus::kValid},
                                     Model().UnitScales(), Model().ZeroOffsets(), {}, {});
              }),
              HasSubstr("sizes do not match"));
}

TEST(Observability, ObservedMarkersNeedTwoCamerasAboveTheThreshold) {
  const KeypointSet& k = KeypointSet::ArmHand28();
  Observations2D obs(2, 3, k, 30);
  const int tip = k.IndexOf("index_tip"), dip = k.IndexOf("index_dip");
  obs.Set(0, 0, tip, 10, 10, 0.9);
  obs.Set(0, 1, tip, 10, 10, 0.9);
  obs.Set(1, 0, dip, 10, 10, 0.9);
  obs.Set(1, 1, dip, 10, 10, 0.3);  // below 0.5
  std::vector<int> marker_of;
  for (int j = 0; j < k.size(); ++j) marker_of.push_back(Model().MarkerIndex(k.Name(j)));
  const std::vector<bool> seen = ObservedMarkers(obs, marker_of, Model().num_markers(), 0.5);
  for (int m = 0; m < Model().num_markers(); ++m)
    EXPECT_EQ(seen[m], m == Model().MarkerIndex("index_tip")) << Model().markers()[m].keypoint;
  const std::vector<bool> low = ObservedMarkersPerFrame(obs, marker_of, Model().num_markers(), 0.3);
  EXPECT_TRUE(low[1 * Model().num_markers() + Model().MarkerIndex("index_dip")]);
}

}  // namespace
}  // namespace hb
