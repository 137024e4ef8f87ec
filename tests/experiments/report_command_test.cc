#include "experiments/report_commands.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/error.h"
#include "results/hdf5_store.h"
#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string Exe() { return std::string(HB_BINARY_DIR) + "/handbench"; }

// One quickstart run (through the real binary) shared by the tests below.
class ReportCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    std::string out;
    status_ = testing::RunCommand(Exe() + " quickstart -j 2 -o " + dir_->File("qs"), &out);
    log_ = new std::string(out);
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete log_;
  }
  void SetUp() override { ASSERT_EQ(status_, 0) << *log_; }
  static std::string Results() { return dir_->File("qs/results.h5"); }
  static testing::TempDir* dir_;
  static std::string* log_;
  static int status_;
};
testing::TempDir* ReportCommand::dir_ = nullptr;
std::string* ReportCommand::log_ = nullptr;
int ReportCommand::status_ = -1;

// The command in results/published/quickstart/README.md, on a fresh run.
TEST_F(ReportCommand, RegeneratesThePublishedQuickstartTables) {
  const std::string out = dir_->File("tables");
  std::string log;
  ASSERT_EQ(testing::RunCommand(Exe() + " report " + Results() + " -o " + out + " --tables-only", &log), 0) << log;
  for (const char* f : {"table2.md", "table2.tex", "table2.csv"}) {
    EXPECT_EQ(testing::ReadFile(out + "/" + f),
              testing::ReadFile(testing::SourcePath(std::string("results/published/quickstart/") + f)))
        << f << " differs from the committed one: regenerate it with the command in "
        << "results/published/quickstart/README.md";
  }
  // Same file -> byte-identical tables.
  const std::string again = dir_->File("tables2");
  ASSERT_EQ(testing::RunCommand(Exe() + " report " + Results() + " -o " + again + " --tables-only", &log), 0);
  EXPECT_EQ(testing::ReadFile(again + "/table2.md"), testing::ReadFile(out + "/table2.md"));
  EXPECT_EQ(testing::ReadFile(again + "/table2.csv"), testing::ReadFile(out + "/table2.csv"));
}

// What the run holds, read from the file (the quickstart's methods change).
struct RunContents {
  std::string trial;
  std::string detector;
  std::vector<std::string> methods;  // sorted
  std::string best_method;           // most finite reconstructed points on (trial, detector)
  int frames = 0;
  Rig rig;
};

RunContents Inspect(const std::string& path) {
  RunContents c;
  const ResultFile f = ResultFile::Open(path);
  c.trial = f.TrialIds().at(0);
  c.detector = f.Detectors(c.trial).at(0);
  c.methods = f.Methods(c.trial, c.detector);
  std::sort(c.methods.begin(), c.methods.end());
  size_t best = 0;
  for (const std::string& m : c.methods) {
    const Reconstruction r = f.ReadReconstruction(c.trial, c.detector, m);
    c.frames = r.keypoints_in_world.num_frames();
    const size_t finite = std::count_if(r.keypoints_in_world.data().begin(), r.keypoints_in_world.data().end(),
                                        [](double v) { return std::isfinite(v); });
    if (c.best_method.empty() || finite > best) c.best_method = m, best = finite;
  }
  c.rig = f.ReadTrial(c.trial).rig;
  return c;
}

TEST_F(ReportCommand, WritesTablesFiguresOverlaysAndAnIndex) {
  const RunContents run = Inspect(Results());
  ASSERT_GE(run.methods.size(), 2u);
  ASSERT_GE(run.frames, 2);
  const std::string out = dir_->File("report");
  const int mid = run.frames / 2;
  std::string log;
  ASSERT_EQ(testing::RunCommand(Exe() + " report " + Results() + " -o " + out + " --overlay-trial " + run.trial +
                                    " --overlay-detector " + run.detector + " --overlay-method " +
                                    run.best_method + " --overlay-frames 0 " + std::to_string(mid) +
                                    " --video-every 100 --angles-trial " + run.trial + " --angles-detector " +
                                    run.detector,
                                &log),
            0)
      << log;
  const std::string index = testing::ReadFile(out + "/README.md");
  const std::string overlay_dir = "overlays/" + run.trial + "__" + run.detector + "__" + run.best_method;
  char mid_name[32];
  std::snprintf(mid_name, sizeof mid_name, "/frame_%06d.png", mid);
  const std::string gc_stem = "figures/gc_curve_" + run.detector;
  const std::string angles_stem = "figures/joint_angles_" + run.trial + "_" + run.detector;
  for (const std::string& f : {std::string("table2.md"), std::string("table2.tex"), std::string("table2.csv"),
                               gc_stem + ".png", gc_stem + ".svg", angles_stem + ".png", angles_stem + ".svg",
                               overlay_dir + "/frame_000000.png", overlay_dir + mid_name,
                               overlay_dir + "/overlay.avi"}) {
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
    EXPECT_THAT(index, HasSubstr("`" + f + "`"));
  }
  // No sweep in the quickstart: said, not drawn.
  EXPECT_THAT(index, HasSubstr("no sweep in the results"));
  EXPECT_FALSE(fs::exists(out + "/figures/error_vs_sweep.png"));

  // Figures decode with OpenCV at the figure size and are not blank.
  const cv::Mat gc = cv::imread(out + "/" + gc_stem + ".png");
  ASSERT_FALSE(gc.empty());
  EXPECT_EQ(gc.cols, 900);
  EXPECT_EQ(gc.rows, 560);
  cv::Mat gray;
  cv::cvtColor(gc, gray, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(gray < 128), 500);
  const std::string svg = testing::ReadFile(out + "/" + gc_stem + ".svg");
  EXPECT_THAT(svg, HasSubstr(">reprojection error threshold d (px)</text>"));
  for (const std::string& m : run.methods) EXPECT_THAT(svg, HasSubstr(">" + m + " (mean, 95% CI)</text>"));
  std::string xml;
  if (testing::RunCommand("command -v xmllint", &xml) == 0) {
    EXPECT_EQ(testing::RunCommand("xmllint --noout " + out + "/" + gc_stem + ".svg", &xml), 0) << xml;
  }
  const std::string angles = testing::ReadFile(out + "/" + angles_stem + ".svg");
  EXPECT_THAT(angles, HasSubstr(">pronation</text>"));
  EXPECT_THAT(angles, HasSubstr(">ground truth</text>"));
  EXPECT_THAT(angles, HasSubstr(">angle (deg)</text>"));

  // Overlay mosaic: every camera at 1/4 of its size, (C + 1) / 2 views per row.
  const int C = static_cast<int>(run.rig.size());
  const int cols = C <= 3 ? C : (C + 1) / 2;
  const int W = run.rig[0].width() / 4, H = run.rig[0].height() / 4;
  const cv::Mat overlay = cv::imread(out + "/" + overlay_dir + mid_name);
  ASSERT_FALSE(overlay.empty());
  EXPECT_EQ(overlay.cols, cols * W);
  EXPECT_EQ(overlay.rows, (C + cols - 1) / cols * H);
  // The keypoint dots (BGR 255, 90, 20) are drawn.
  cv::Mat dots;
  cv::inRange(overlay, cv::Scalar(200, 50, 0), cv::Scalar(255, 130, 60), dots);
  EXPECT_GT(cv::countNonZero(dots), C * 21 * 5);
  cv::VideoCapture video(out + "/" + overlay_dir + "/overlay.avi");
  ASSERT_TRUE(video.isOpened());
  EXPECT_EQ(video.get(cv::CAP_PROP_FRAME_COUNT), (run.frames + 99) / 100);  // frames 0, 100, ...
  EXPECT_EQ(video.get(cv::CAP_PROP_FRAME_WIDTH), cols * W);
}

TEST_F(ReportCommand, BadInputGivesClearErrors) {
  std::string log;
  // A compare baseline that is not in the results.
  EXPECT_EQ(testing::RunCommand(Exe() + " report " + Results() + " -o " + dir_->File("bad") +
                                    " --tables-only --baseline no_such_method",
                                &log),
            1);
  const RunContents run = Inspect(Results());
  EXPECT_THAT(log, HasSubstr("Unknown method 'no_such_method'"));
  EXPECT_THAT(log, HasSubstr("Known: " + Join(run.methods, ", ")));
  // A truncated results file.
  const std::string truncated = dir_->File("truncated.h5");
  fs::copy_file(Results(), truncated, fs::copy_options::overwrite_existing);
  fs::resize_file(truncated, fs::file_size(truncated) / 2);
  EXPECT_EQ(testing::RunCommand(Exe() + " report " + truncated + " -o " + dir_->File("bad2"), &log), 1);
  EXPECT_THAT(log, HasSubstr(truncated));
  // A missing one.
  EXPECT_EQ(testing::RunCommand(Exe() + " report " + dir_->File("none.h5") + " -o " + dir_->File("bad3"), &log), 1);
  EXPECT_THAT(log, HasSubstr("none.h5"));
  // Unknown overlay names list the known ones.
  EXPECT_EQ(testing::RunCommand(Exe() + " report " + Results() + " -o " + dir_->File("bad4") +
                                    " --overlay-method no_such_method --no-video --overlay-frames 0",
                                &log),
            1);
  EXPECT_THAT(log, HasSubstr("Unknown method 'no_such_method'"));
  EXPECT_EQ(testing::RunCommand(Exe() + " report " + Results() + " -o " + dir_->File("bad5") +
                                    " --joints elbow --no-overlays",
                                &log),
            1);
  EXPECT_THAT(log, HasSubstr("Unknown joint 'elbow'"));
}

// A hand-made results file: the given compare section, methods a and b,
// 3 trials (s00_A_1 ... s02_A_1) of detector "det"; fill(t, m, &r) sets each
// record's status and metrics.
void WriteHandMadeResults(const std::string& path, const std::string& compare,
                          const std::function<void(int, const std::string&, TaskRecord*)>& fill) {
  ResultFile f = ResultFile::Create(path);
  RunMetadata meta;
  meta.config_yaml = "name: x\ncompare: " + compare + "\nmethods:\n"
                     "  - {name: a, plugin: dlt}\n  - {name: b, plugin: dlt}\n";
  meta.kind = "results";
  f.WriteMeta(meta);
  for (int t = 0; t < 3; ++t) {
    for (const char* m : {"a", "b"}) {
      TaskRecord r;
      r.id = StrCat("t", t, m);
      r.trial_id = StrCat("s0", t, "_A_1");
      r.subject = StrCat("s0", t);
      r.detector = "det";
      r.method = m;
      fill(t, m, &r);
      f.WriteTaskRecord(r);
    }
  }
}

// A hand-made results file with a failed task and no trials: the report
// still writes, counts the failure and says what it could not draw.
TEST(Report, FailedTasksAndMissingTrialsAreReported) {
  testing::TempDir dir;
  const std::string path = dir.File("results.h5");
  WriteHandMadeResults(path, "{baseline: a, tests: [paired_t, wilcoxon]}",
                       [](int t, const std::string& m, TaskRecord* r) {
                         r->status = (t == 2 && m == "b") ? "failed" : "ok";
                         if (r->status == "ok") {
                           r->metrics = {{"gc_10px", 0.5 + 0.1 * t + (m[0] == 'b' ? 0.2 : 0)},
                                         {"pixel_mpjpe_mm", 5.0 - t}};
                           r->gc_curve_thresholds_px = {0, 10};
                           r->gc_curve = {0, 0.5};
                         } else {
                           r->error = "did not converge";
                         }
                       });
  ReportOptions o;
  o.out_dir = dir.File("out");
  std::ostringstream log;
  const ReportSummary s = WriteReport(path, o, log);
  const std::string md = testing::ReadFile(o.out_dir + "/table2.md");
  EXPECT_THAT(md, HasSubstr("| 2 | 1 (a 0, b 1) |"));
  EXPECT_THAT(md, HasSubstr("failed task t2b (det, b, s02_A_1): did not converge"));
  EXPECT_THAT(md, HasSubstr("dropped from a (1 of 3): s02_A_1"));
  const std::string index = testing::ReadFile(o.out_dir + "/README.md");
  EXPECT_THAT(index, HasSubstr("`figures/gc_curve_det.png`"));
  EXPECT_THAT(index, HasSubstr("the file has no trials"));
  // Figures from the hand-made curves: one subject per point has n = 1 per subject.
  EXPECT_TRUE(fs::exists(o.out_dir + "/figures/gc_curve_det.svg"));
}


// metrics.gc_thresholds_px without 10: the GC column is the largest threshold
// the tasks have, said in the caption, the header and the notes.
TEST(Report, GcColumnFallsBackToTheLargestThreshold) {
  testing::TempDir dir;
  const std::string path = dir.File("results.h5");
  WriteHandMadeResults(path, "{baseline: a}", [](int t, const std::string& m, TaskRecord* r) {
    r->status = "ok";
    r->metrics = {{"gc_1px", 0.1 * t}, {"gc_2.5px", 0.4 + 0.1 * t + (m[0] == 'b' ? 0.1 : 0)},
                  {"pixel_mpjpe_mm", 5.0 - t}};
  });
  ReportOptions o;
  o.out_dir = dir.File("out");
  o.overlays = false;
  std::ostringstream log;
  WriteReport(path, o, log);
  const std::string md = testing::ReadFile(o.out_dir + "/table2.md");
  EXPECT_THAT(md, HasSubstr("GC q(2.5, 0.5)"));
  EXPECT_THAT(md, HasSubstr("geometric consistency q(2.5 px, 0.5)"));
  EXPECT_THAT(md, HasSubstr("the tasks have no GC at 10 px"));
  EXPECT_THAT(md, HasSubstr("0.500 ± 0.100"));  // a: 0.4, 0.5, 0.6
}

// A hand-made sweep: the error-against-noise figure, x = the swept value.
TEST(Report, SweepGivesTheErrorAgainstNoiseFigure) {
  testing::TempDir dir;
  const std::string path = dir.File("results.h5");
  {
    ResultFile f = ResultFile::Create(path);
    RunMetadata meta;
    meta.config_yaml = "name: x\ncompare: {baseline: a, tests: [paired_t]}\n";
    f.WriteMeta(meta);
    for (int p = 0; p < 3; ++p) {
      for (int t = 0; t < 3; ++t) {
        for (const char* m : {"a", "b"}) {
          TaskRecord r;
          r.id = StrCat("p", p, "t", t, m);
          r.trial_id = StrCat("s0", t, "_A_1");
          r.subject = StrCat("s0", t);
          r.detector = StrCat("det@p", p);
          r.method = m;
          r.sweep_point = p;
          r.sweep_label = StrCat("detectors.0.epe_px=", 2 << p);
          r.status = "ok";
          r.metrics = {{"gc_10px", 0.9 - 0.1 * p - 0.01 * t}, {"pixel_mpjpe_mm", 1.0 + p + 0.1 * t + (m[0] == 'b')}};
          f.WriteTaskRecord(r);
        }
      }
    }
  }
  ReportOptions o;
  o.out_dir = dir.File("out");
  std::ostringstream log;
  WriteReport(path, o, log);
  const cv::Mat fig = cv::imread(o.out_dir + "/figures/error_vs_sweep.png");
  ASSERT_FALSE(fig.empty());
  EXPECT_EQ(fig.cols, 2 * 430);  // two panels: pixel MPJPE and GC (no ground truth)
  EXPECT_EQ(fig.rows, 470);
  const std::string svg = testing::ReadFile(o.out_dir + "/figures/error_vs_sweep.svg");
  EXPECT_THAT(svg, HasSubstr(">detectors.0.epe_px (px)</text>"));
  EXPECT_THAT(svg, HasSubstr(">det / b</text>"));
  EXPECT_THAT(testing::ReadFile(o.out_dir + "/table2.md"), HasSubstr("| det@p2 (detectors.0.epe_px=8) |"));
  EXPECT_THAT(testing::ReadFile(o.out_dir + "/README.md"), HasSubstr("`figures/error_vs_sweep.svg`"));
}

}  // namespace
}  // namespace hb
