// The calibration warnings (docs/calibration.md "Diagnostics"): a poorly
// covered camera, an RMS far above the others, a board seen at too few
// angles, too many outliers; and none for a good camera.

#include "core/calibration/diagnostics.h"

#include <gtest/gtest.h>

#include "core/random.h"

namespace hb {
namespace {

int CountWith(const std::vector<std::string>& warnings, const std::string& a, const std::string& b) {
  int n = 0;
  for (const std::string& w : warnings) n += w.find(a) != std::string::npos && w.find(b) != std::string::npos;
  return n;
}

TEST(CalibrationDiagnostics, WarningsNameTheCameraAndGiveAdvice) {
  BoardObservations obs;
  obs.cameras = {"good", "other", "bad"};
  obs.image_sizes.assign(3, Eigen::Vector2i(1000, 800));
  const std::vector<std::vector<bool>> usable(3, std::vector<bool>(10, true));
  CalibrationResult r;
  Rng rng(1);
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < 400; ++k) {
      CornerResidual e;
      e.camera = c;
      // The bad camera sees only a small patch and fits 5x worse, with outliers.
      e.pixel = c < 2 ? Eigen::Vector2d(rng.Uniform(0, 999), rng.Uniform(0, 799))
                      : Eigen::Vector2d(rng.Uniform(400, 500), rng.Uniform(300, 400));
      const double sigma = c < 2 ? 0.2 : 1.0;
      e.error_px = Eigen::Vector2d(rng.Normal(0, sigma), rng.Normal(0, sigma));
      e.outlier = c == 2 && k % 10 == 0;
      r.residuals.push_back(e);
    }
  const std::vector<std::vector<double>> tilts = {{0, 20, 45}, {5, 30, 50}, {10, 12}};
  calibration_internal::FillDiagnostics(obs, usable, tilts, DiagnosticsOptions(), &r);
  ASSERT_EQ(r.cameras.size(), 3u);
  EXPECT_NEAR(r.cameras[0].rms_px, 0.2, 0.03);
  EXPECT_EQ(r.cameras[2].outliers, 40);
  EXPECT_GT(r.cameras[0].coverage, 0.95);
  EXPECT_LT(r.cameras[2].coverage, 0.05);
  EXPECT_EQ(CountWith(r.warnings, "camera good", ""), 0) << r.warnings.size();
  EXPECT_EQ(CountWith(r.warnings, "camera other", ""), 0);
  EXPECT_EQ(CountWith(r.warnings, "camera bad", "cover only"), 1);
  EXPECT_EQ(CountWith(r.warnings, "camera bad", "the median of the cameras"), 1);
  EXPECT_EQ(CountWith(r.warnings, "camera bad", "too few angles"), 1);
  EXPECT_EQ(CountWith(r.warnings, "camera bad", "outliers"), 1);
  for (const std::string& w : r.warnings) EXPECT_GT(w.size(), 80u) << "advice missing: " << w;
}

TEST(CalibrationDiagnostics, ALargeProjectionUncertaintyIsAWarningWithAdvice) {
  BoardObservations obs;
  obs.cameras = {"sharp", "vague"};
  obs.image_sizes.assign(2, Eigen::Vector2i(1000, 800));
  const std::vector<std::vector<bool>> usable(2, std::vector<bool>(10, true));
  CalibrationResult r;
  r.uncertainty.distance_m = 2.5;
  for (int c = 0; c < 2; ++c) {
    CameraUncertainty u;
    u.centre_px = 0.05;
    u.worst_px = c == 0 ? 0.4 : 1.7;
    u.worst_pixel = Eigen::Vector2d(990, 10);
    r.uncertainty.cameras.push_back(u);
  }
  const std::vector<std::vector<double>> tilts = {{0, 40}, {0, 40}};
  DiagnosticsOptions options;  // warning above 1 px
  calibration_internal::FillDiagnostics(obs, usable, tilts, options, &r);
  EXPECT_EQ(CountWith(r.warnings, "camera sharp", "projection uncertainty"), 0);
  ASSERT_EQ(CountWith(r.warnings, "camera vague", "projection uncertainty"), 1);
  EXPECT_EQ(CountWith(r.warnings, "reaches 1.7 px", "near the top-right corner"), 1) << r.warnings[0];
  EXPECT_EQ(CountWith(r.warnings, "(2.5 m)", "Record more board views"), 1);
  options.uncertainty_warning_px = 0.3;
  r.warnings.clear();
  calibration_internal::FillDiagnostics(obs, usable, tilts, options, &r);
  EXPECT_EQ(CountWith(r.warnings, "camera sharp", "projection uncertainty"), 1);
  // Skipped: no warning.
  r.uncertainty.skipped = "not requested";
  r.warnings.clear();
  calibration_internal::FillDiagnostics(obs, usable, tilts, options, &r);
  EXPECT_EQ(CountWith(r.warnings, "projection uncertainty", ""), 0);
}

TEST(CalibrationDiagnostics, ImageRegionNames) {
  using calibration_internal::ImageRegionName;
  EXPECT_EQ(ImageRegionName({500, 400}, 1000, 800), "the image centre");
  EXPECT_EQ(ImageRegionName({0, 0}, 1000, 800), "the top-left corner");
  EXPECT_EQ(ImageRegionName({999, 799}, 1000, 800), "the bottom-right corner");
  EXPECT_EQ(ImageRegionName({500, 10}, 1000, 800), "the top edge");
  EXPECT_EQ(ImageRegionName({10, 400}, 1000, 800), "the left edge");
}

}  // namespace
}  // namespace hb
