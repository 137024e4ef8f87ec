#include "results/detector_stats.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "core/error.h"
#include "tests/results/four_cameras.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(AverageRanks, TiesGetTheMeanOfTheirRanks) {
  EXPECT_EQ(AverageRanks({3, 1, 2, 2, 5}), (std::vector<double>{4, 1, 2.5, 2.5, 5}));
  EXPECT_EQ(AverageRanks({7, 7, 7}), (std::vector<double>{2, 2, 2}));
  EXPECT_THAT(testing::ErrorOf([] { AverageRanks({1, kNaN}); }), HasSubstr("not finite"));
}

TEST(SpearmanCorrelation, MatchesWorkedExamplesWithTies) {
  // x = [1 2 2 3 4] -> ranks [1 2.5 2.5 4 5]; y = [2 1 4 3 5] -> [2 1 4 3 5];
  // centred on 3: sum dx dy = 2 + 1 - 0.5 + 0 + 4 = 6.5, sum dx^2 = 9.5,
  // sum dy^2 = 10.
  EXPECT_NEAR(SpearmanCorrelation({1, 2, 2, 3, 4}, {2, 1, 4, 3, 5}), 6.5 / std::sqrt(9.5 * 10),
              1e-15);
  // Ties in y: [1 1 2 3 3 3] -> [1.5 1.5 3 5 5 5]; x ranks 1..6, centred on 3.5:
  // sum dx dy = 15, sum dx^2 = 17.5, sum dy^2 = 15.
  EXPECT_NEAR(SpearmanCorrelation({1, 2, 3, 4, 5, 6}, {1, 1, 2, 3, 3, 3}),
              15 / std::sqrt(17.5 * 15), 1e-15);
  // Monotone transforms do not change rho; reversing one flips its sign.
  EXPECT_NEAR(SpearmanCorrelation({0.1, 0.5, 0.9, 0.2}, {10, 50, 90, 20}), 1, 1e-15);
  EXPECT_NEAR(SpearmanCorrelation({0.1, 0.5, 0.9, 0.2}, {-1, -5, -9, -2}), -1, 1e-15);
  // Undefined: constant input or a single pair.
  EXPECT_TRUE(std::isnan(SpearmanCorrelation({1, 1, 1}, {1, 2, 3})));
  EXPECT_TRUE(std::isnan(SpearmanCorrelation({1}, {2})));
  EXPECT_THAT(testing::ErrorOf([] { SpearmanCorrelation({1, 2}, {1}); }),
              HasSubstr("x has 2 values, y 1"));
}

TEST(Auroc, IsMannWhitneyUOverN1N2) {
  // Positives 0.9, 0.7, 0.7; negatives 0.7, 0.5. Pairs (pos > neg = 1, tie =
  // 1/2): 0.9: 1 + 1; 0.7: 0.5 + 1; 0.7: 0.5 + 1 -> U = 5 of 6.
  EXPECT_NEAR(Auroc({0.9, 0.7, 0.7, 0.7, 0.5}, {1, 1, 1, 0, 0}), 5.0 / 6, 1e-15);
  EXPECT_DOUBLE_EQ(Auroc({3, 4, 1, 2}, {1, 1, 0, 0}), 1);
  EXPECT_DOUBLE_EQ(Auroc({1, 2, 3, 4}, {1, 1, 0, 0}), 0);
  EXPECT_DOUBLE_EQ(Auroc({5, 5, 5, 5}, {1, 0, 1, 0}), 0.5);
  EXPECT_TRUE(std::isnan(Auroc({1, 2}, {1, 1})));
}

TEST(QuantileOfSorted, InterpolatesLinearlyBetweenOrderStatistics) {
  const std::vector<double> v = {1, 2, 3, 4};
  EXPECT_DOUBLE_EQ(QuantileOfSorted(v, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(QuantileOfSorted(v, 0.9), 3.7);  // h = 0.9 * 3 = 2.7
  EXPECT_DOUBLE_EQ(QuantileOfSorted(v, 0), 1);
  EXPECT_DOUBLE_EQ(QuantileOfSorted(v, 1), 4);
  EXPECT_TRUE(std::isnan(QuantileOfSorted({}, 0.5)));
}

TEST(ConfidenceErrorStatistics, BinsSharesAndAurocFromAKnownSample) {
  // 20 pairs: confidence k/20 (k = 1..20), error 21 - k px (so rho = -1);
  // plus a missing detection and a NaN error, which are excluded.
  std::vector<double> conf, err;
  for (int k = 1; k <= 20; ++k) conf.push_back(k / 20.0), err.push_back(21 - k);
  conf.push_back(0), err.push_back(3);
  conf.push_back(0.5), err.push_back(kNaN);
  ConfidenceErrorOptions o;
  o.gross_threshold = 10;
  const ConfidenceErrorStats s = ConfidenceErrorStatistics(conf, err, o);
  ASSERT_EQ(s.status, MetricStatus::kOk);
  EXPECT_EQ(s.n, 20);
  EXPECT_EQ(s.excluded, 2);
  EXPECT_NEAR(s.spearman, -1, 1e-15);
  // Errors > 10 px: 11..20 px, at confidences 0.05..0.5 (k = 1..10).
  EXPECT_EQ(s.gross, 10);
  EXPECT_DOUBLE_EQ(s.gross_share, 0.5);
  EXPECT_DOUBLE_EQ(s.gross_confident_share, 0.1);  // only k = 10 (confidence 0.5)
  EXPECT_DOUBLE_EQ(s.confident_share, 11.0 / 20);
  EXPECT_DOUBLE_EQ(s.auroc_gross, 1);  // every gross error is less confident
  EXPECT_DOUBLE_EQ(s.error_mean, 10.5);
  EXPECT_DOUBLE_EQ(s.error_median, 10.5);
  EXPECT_DOUBLE_EQ(s.error_p90, 18.1);  // h = 0.9 * 19 = 17.1 -> 18 + 0.1
  ASSERT_EQ(s.confidence_deciles.size(), 9u);
  EXPECT_DOUBLE_EQ(s.confidence_deciles[4], 0.525);
  // Deciles: two pairs each; the lowest holds k = 1, 2 (errors 20, 19).
  ASSERT_EQ(s.rank_bins.size(), 10u);
  EXPECT_EQ(s.rank_bins[0].n, 2);
  EXPECT_DOUBLE_EQ(s.rank_bins[0].lo, 0.05);
  EXPECT_DOUBLE_EQ(s.rank_bins[0].hi, 0.10);
  EXPECT_DOUBLE_EQ(s.rank_bins[0].error_median, 19.5);
  EXPECT_DOUBLE_EQ(s.rank_bins[0].error_p90, 19.9);
  EXPECT_DOUBLE_EQ(s.rank_bins[0].gross_share, 1);
  EXPECT_DOUBLE_EQ(s.rank_bins[9].error_median, 1.5);
  // Fixed bins [0, 0.1), ..., [0.9, 1.0]: [0.9, 1] holds k = 18, 19, 20 (the
  // closed end takes 1.0); [0, 0.1) holds k = 1 only.
  ASSERT_EQ(s.fixed_bins.size(), 10u);
  EXPECT_EQ(s.fixed_bins[0].n, 1);
  EXPECT_EQ(s.fixed_bins[9].n, 3);
  EXPECT_DOUBLE_EQ(s.fixed_bins[9].error_median, 2);
  int64_t total = 0;
  for (const ConfidenceBin& b : s.fixed_bins) total += b.n;
  EXPECT_EQ(total, 20);
}

TEST(ConfidenceErrorStatistics, EmptyInputAndBadOptions) {
  const ConfidenceErrorStats s = ConfidenceErrorStatistics({0, 0.5}, {1, kNaN});
  EXPECT_EQ(s.status, MetricStatus::kNoUsablePoints);
  EXPECT_EQ(s.excluded, 2);
  EXPECT_TRUE(std::isnan(s.spearman));
  ConfidenceErrorOptions o;
  o.fixed_bin_edges = {0, 0.5, 0.5, 1};
  EXPECT_THAT(testing::ErrorOf([&] { ConfidenceErrorStatistics({0.5}, {1}, o); }),
              HasSubstr("fixed_bin_edges[2] = 0.5"));
  EXPECT_THAT(testing::ErrorOf([] { ConfidenceErrorStatistics({0.5}, {1, 2}); }),
              HasSubstr("1 confidences, 2 errors"));
}

TEST(GrossErrorRuns, CountsRunsAlongEachTrack) {
  // One camera, two keypoints, 11 frames. Keypoint 0: runs of 2, 1 (ended by
  // a NaN) and 5 frames; keypoint 1: one run of 1 at the end.
  DetectionErrors e(11, 1, 2, "px");
  const std::vector<double> k0 = {20, 20, 1, 20, kNaN, 20, 20, 20, 20, 20, 5};
  for (int t = 0; t < 11; ++t) e.at(t, 0, 0) = k0[t], e.at(t, 0, 1) = t == 10 ? 30 : 2;
  const GrossRunStats s = GrossErrorRuns(e, 10);
  EXPECT_EQ(s.gross, 9);
  EXPECT_EQ(s.runs, 4);
  EXPECT_DOUBLE_EQ(s.mean_run_frames, 9.0 / 4);
  EXPECT_DOUBLE_EQ(s.share_in_runs_ge2, 7.0 / 9);
  EXPECT_DOUBLE_EQ(s.share_in_runs_ge5, 5.0 / 9);
  EXPECT_EQ(s.max_run_frames, 5);
  EXPECT_EQ(s.histogram[0], 2);
  EXPECT_EQ(s.histogram[1], 1);
  EXPECT_EQ(s.histogram[4], 1);
  const GrossRunStats twice = MergeGrossRuns({s, s});
  EXPECT_EQ(twice.runs, 8);
  EXPECT_DOUBLE_EQ(twice.share_in_runs_ge2, 7.0 / 9);
  const GrossRunStats none = GrossErrorRuns(DetectionErrors(3, 1, 1, "px"), 10);
  EXPECT_EQ(none.runs, 0);
  EXPECT_TRUE(std::isnan(none.mean_run_frames));
}

using testing::FourCameras;

TEST(AgreementErrors, LeavesEachCameraOutAndComparesWithTheReprojection) {
  const Rig rig = FourCameras();
  const KeypointSet set("two", {"a", "b"}, {});
  Points3D truth(2, 2);
  truth.at(0, 0) = Eigen::Vector3d(0.1, 0.2, 0.0);
  truth.at(0, 1) = Eigen::Vector3d(-0.2, 0.1, 0.1);
  truth.at(1, 0) = Eigen::Vector3d(0.0, -0.1, 0.2);
  truth.at(1, 1) = Eigen::Vector3d(0.3, 0.0, -0.1);
  Observations2D obs(2, 4, set, 30);
  // Detections: the true projection moved by (3, 4) px (5 px) in camera c2,
  // exact elsewhere; keypoint b of frame 1 seen by c0 and c1 only.
  for (int t = 0; t < 2; ++t)
    for (int c = 0; c < 4; ++c)
      for (int j = 0; j < 2; ++j) {
        if (t == 1 && j == 1 && c >= 2) continue;
        const Eigen::Vector2d q = rig[c].Project(truth.at(t, j));
        obs.Set(t, c, j, q.x() + (c == 2 ? 3 : 0), q.y() + (c == 2 ? 4 : 0), 0.2 + 0.1 * c);
      }
  // A stand-in triangulation that returns the truth and checks what it gets.
  int calls = 0;
  const TriangulateFn exact = [&](const Rig& r, const Observations2D& o) {
    ++calls;
    EXPECT_EQ(r.size(), 3u);
    EXPECT_EQ(o.num_cameras(), 3);
    for (const Detection2D& d : o.data())
      if (!d.IsMissing()) {
        EXPECT_EQ(d.confidence, 1);  // unit weights by default
      }
    return truth;
  };
  std::vector<double> reference;
  const DetectionErrors e = AgreementErrors(rig, obs, exact, {}, &reference);
  EXPECT_EQ(calls, 4);
  const DetectionErrors gt = GroundTruthErrors(rig, obs, truth);
  EXPECT_NEAR(e.at(0, 2, 0), 5, 1e-9);
  EXPECT_NEAR(gt.at(0, 2, 0), 5, 1e-9);
  EXPECT_NEAR(e.at(0, 0, 1), 0, 1e-9);
  // (1, b): camera c0's reference comes from c1 alone -> NaN; c2, c3 have no
  // detection -> NaN, but their reference (from c0, c1) exists.
  EXPECT_TRUE(std::isnan(e.at(1, 0, 1)));
  EXPECT_TRUE(std::isnan(e.at(1, 2, 1)));
  EXPECT_TRUE(std::isfinite(reference[e.Index(1, 2, 1) * 2]));
  EXPECT_TRUE(std::isnan(reference[e.Index(1, 0, 1) * 2]));
  // min_confidence 0.35 leaves c0 (0.2) and c1 (0.3) out of every reference:
  // (0, a) of c0 keeps c2, c3 (2 others) -> defined; of c2: c3 only -> NaN.
  AgreementOptions gated;
  gated.min_confidence = 0.35;
  const DetectionErrors g = AgreementErrors(rig, obs, exact, gated);
  EXPECT_NEAR(g.at(0, 0, 0), 0, 1e-9);
  EXPECT_TRUE(std::isnan(g.at(0, 2, 0)));
  // Bad input.
  EXPECT_THAT(testing::ErrorOf([&] {
                AgreementErrors(Rig({rig[0], rig[1]}), obs.SelectCameras({0, 1}), exact);
              }),
              HasSubstr("at least 3"));
  AgreementOptions bad;
  bad.min_other_cameras = 1;
  EXPECT_THAT(testing::ErrorOf([&] { AgreementErrors(rig, obs, exact, bad); }),
              HasSubstr("min_other_cameras >= 2"));
}

TEST(TrackDebiasedErrors, RemovesEachTracksMedianOffset) {
  // One camera, one keypoint, 12 frames: the detection sits (3, 4) px off the
  // reference in every frame but frame 5, where it is (9, 12) off; frame 7 has
  // no reference. Less the median offset (3, 4): 0 everywhere, 10 px at frame 5.
  const KeypointSet set("one", {"a"}, {});
  Observations2D obs(12, 1, set, 30);
  std::vector<double> reference(12 * 2, kNaN);
  for (int t = 0; t < 12; ++t) {
    obs.Set(t, 0, 0, 100 + (t == 5 ? 9 : 3), 50 + (t == 5 ? 12 : 4), 0.8);
    if (t != 7) reference[2 * t] = 100, reference[2 * t + 1] = 50;
  }
  const DetectionErrors e = TrackDebiasedErrors(obs, reference);
  EXPECT_DOUBLE_EQ(e.at(0, 0, 0), 0);
  EXPECT_DOUBLE_EQ(e.at(5, 0, 0), 10);
  EXPECT_TRUE(std::isnan(e.at(7, 0, 0)));
  // Too few frames with a reference: NaN throughout.
  EXPECT_TRUE(std::isnan(TrackDebiasedErrors(obs, reference, 12).at(0, 0, 0)));
  EXPECT_THAT(testing::ErrorOf([&] { TrackDebiasedErrors(obs, {1, 2}); }),
              HasSubstr("2 reference values"));
}

TEST(ViewSizes, MedianDiagonalOverFramesAndNormalisedErrors) {
  const KeypointSet set("three", {"a", "b", "c"}, {});
  Observations2D obs(3, 1, set, 30);
  // Frames 0 and 1: a 30 x 40 box (diagonal 50); frame 2: a wild detection
  // makes it 300 x 400 (500); the median over frames is 50.
  for (int t = 0; t < 3; ++t) {
    obs.Set(t, 0, 0, 100, 100, 0.9);
    obs.Set(t, 0, 1, 130, 140, 0.9);
    obs.Set(t, 0, 2, t == 2 ? 400 : 110, t == 2 ? 500 : 120, 0.9);
  }
  const std::vector<double> size = ViewSizesPx(obs, {0, 1, 2});
  ASSERT_EQ(size.size(), 1u);
  EXPECT_DOUBLE_EQ(size[0], 50);
  DetectionErrors e(3, 1, 3, "px");
  e.at(0, 0, 0) = 5;
  const DetectionErrors n = NormalisedErrors(e, size);
  EXPECT_DOUBLE_EQ(n.at(0, 0, 0), 0.1);
  EXPECT_TRUE(std::isnan(n.at(1, 0, 0)));
  EXPECT_THAT(testing::ErrorOf([&] { ViewSizesPx(obs, {3}); }), HasSubstr("outside 0..2"));
}

}  // namespace
}  // namespace hb
