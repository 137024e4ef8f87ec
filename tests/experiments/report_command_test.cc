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

std::string Exe() { return testing::HandbenchExe(); }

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

// The quickstart's tasks carry detector metrics against the ground truth
// (metrics.detector_metrics: auto on synthetic trials): the report draws the
// ground-truth leaderboard, lists it, and draws no agreement one; a second
// report (a fresh process) writes the same SVG byte for byte.
TEST_F(ReportCommand, DetectorLeaderboardIsWrittenAndIdenticalTwice) {
  std::string log;
  const std::string a = dir_->File("board_a"), b = dir_->File("board_b");
  for (const std::string& out : {a, b})
    ASSERT_EQ(testing::RunCommand(Exe() + " report " + Results() + " -o " + out + " --no-overlays", &log), 0)
        << log;
  const std::string stem = "figures/detector_leaderboard_ground_truth";
  const std::string index = testing::ReadFile(a + "/README.md");
  for (const std::string& f : {stem + ".png", stem + ".svg"}) {
    EXPECT_TRUE(fs::exists(a + "/" + f)) << f;
    EXPECT_THAT(index, HasSubstr("`" + f + "`: detectors ranked by PCK@5 px"));
  }
  EXPECT_FALSE(fs::exists(a + "/figures/detector_leaderboard_agreement.svg"));
  const std::string svg = testing::ReadFile(a + "/" + stem + ".svg");
  EXPECT_THAT(svg, HasSubstr(">threshold d (px)</text>"));
  EXPECT_THAT(svg, HasSubstr(">1. "));
  EXPECT_EQ(svg, testing::ReadFile(b + "/" + stem + ".svg"));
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
  EXPECT_GE(gc.rows, 560);  // taller by a line per wrapped note line
  cv::Mat gray;
  cv::cvtColor(gc, gray, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(gray < 128), 500);
  const std::string svg = testing::ReadFile(out + "/" + gc_stem + ".svg");
  EXPECT_THAT(svg, HasSubstr(">reprojection error threshold d (px)</text>"));
  // The quickstart has 2 subjects: per-trial curves, no band (3 or more: the band).
  for (const std::string& m : run.methods) {
    EXPECT_THAT(svg, ::testing::AnyOf(HasSubstr(">" + m + " (mean, 95% CI)</text>"),
                                      HasSubstr(">" + m + " (mean; thin: trials)</text>")));
  }
  std::string xml;
  if (testing::RunCommand("command -v xmllint", &xml) == 0) {
    EXPECT_EQ(testing::RunCommand("xmllint --noout " + out + "/" + gc_stem + ".svg", &xml), 0) << xml;
  }
  const std::string angles = testing::ReadFile(out + "/" + angles_stem + ".svg");
  EXPECT_THAT(angles, HasSubstr(">pronation</text>"));
  EXPECT_THAT(angles, HasSubstr(">ground truth</text>"));
  EXPECT_THAT(angles, HasSubstr(">angle (deg)</text>"));

  // Overlay mosaic: every camera's view cropped to its hand keypoints
  // (HandWindow), cells as large as the largest view, (C + 1) / 2 per row.
  const int C = static_cast<int>(run.rig.size());
  const int cols = C <= 3 ? C : (C + 1) / 2;
  const ResultFile file = ResultFile::Open(Results());
  const KeypointSet keypoints = file.ReadTrial(run.trial).keypoints;
  const Reconstruction rec = file.ReadReconstruction(run.trial, run.detector, run.best_method);
  const Observations2D obs = file.ReadObservations(run.trial, run.detector);
  int W = 0, H = 0;
  for (int c = 0; c < C; ++c) {
    const OverlayWindow w = HandWindow(HandPoints(run.rig[c], keypoints, rec, obs, mid, c, 0.5),
                                       run.rig[c].width(), run.rig[c].height(), 4);
    EXPECT_TRUE(w.cropped) << c;
    EXPECT_LE(std::max(w.out_width, w.out_height), kOverlayMaxViewPx);
    W = std::max(W, w.out_width), H = std::max(H, w.out_height);
  }
  const cv::Mat overlay = cv::imread(out + "/" + overlay_dir + mid_name);
  ASSERT_FALSE(overlay.empty());
  EXPECT_EQ(overlay.cols, cols * W);
  EXPECT_EQ(overlay.rows, (C + cols - 1) / cols * H);
  EXPECT_THAT(index, HasSubstr("each view cropped to the hand keypoints"));
  // The keypoint dots (BGR 255, 90, 20) are drawn.
  cv::Mat dots;
  cv::inRange(overlay, cv::Scalar(200, 50, 0), cv::Scalar(255, 130, 60), dots);
  EXPECT_GT(cv::countNonZero(dots), C * 21 * 5);
  cv::VideoCapture video(out + "/" + overlay_dir + "/overlay.avi");
  ASSERT_TRUE(video.isOpened());
  EXPECT_EQ(video.get(cv::CAP_PROP_FRAME_COUNT), (run.frames + 99) / 100);  // frames 0, 100, ...
  // The video: one crop per camera around its hand keypoints in all the video's frames.
  int video_w = 0;
  for (int c = 0; c < C; ++c) {
    std::vector<Eigen::Vector2d> points;
    for (int t = 0; t < run.frames; t += 100) {
      const std::vector<Eigen::Vector2d> p = HandPoints(run.rig[c], keypoints, rec, obs, t, c, 0.5);
      points.insert(points.end(), p.begin(), p.end());
    }
    video_w =
        std::max(video_w, HandWindow(points, run.rig[c].width(), run.rig[c].height(), 4).out_width);
  }
  EXPECT_EQ(video.get(cv::CAP_PROP_FRAME_WIDTH), cols * video_w);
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

// The text of an SVG figure's text layer, labels joined by spaces and
// unescaped: wrapped notes read as one sentence.
std::string SvgText(const std::string& svg) {
  std::string text;
  for (size_t open = svg.find("<text "); open != std::string::npos;
       open = svg.find("<text ", open + 1)) {
    const size_t begin = svg.find('>', open) + 1;
    text += (text.empty() ? "" : " ") + svg.substr(begin, svg.find("</text>", begin) - begin);
  }
  for (const auto& [escaped, plain] :
       {std::make_pair("&lt;", "<"), std::make_pair("&gt;", ">"), std::make_pair("&quot;", "\""),
        std::make_pair("&apos;", "'"), std::make_pair("&amp;", "&")}) {
    for (size_t at = text.find(escaped); at != std::string::npos; at = text.find(escaped, at + 1)) {
      text.replace(at, std::string(escaped).size(), plain);
    }
  }
  return text;
}

// A hand-made sweep: the error-against-noise figure, x = the swept value.
// The last point has 2 trials: no band there.
TEST(Report, SweepGivesTheErrorAgainstNoiseFigure) {
  testing::TempDir dir;
  const std::string path = dir.File("results.h5");
  {
    ResultFile f = ResultFile::Create(path);
    RunMetadata meta;
    meta.config_yaml = "name: x\ncompare: {baseline: a, tests: [paired_t]}\n";
    f.WriteMeta(meta);
    for (int p = 0; p < 3; ++p) {
      for (int t = 0; t < (p == 2 ? 2 : 3); ++t) {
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
  EXPECT_GE(fig.rows, 470);      // taller by a line per wrapped note line
  const std::string svg = testing::ReadFile(o.out_dir + "/figures/error_vs_sweep.svg");
  EXPECT_THAT(svg, HasSubstr("viewBox=\"0 0 860 " + std::to_string(fig.rows) + "\""));
  EXPECT_THAT(SvgText(svg),
              HasSubstr("2 or more trial(s) per point; no band where a point has fewer than 3 "
                        "trials"));
  EXPECT_THAT(svg, HasSubstr(">detectors.0.epe_px (px)</text>"));
  EXPECT_THAT(svg, HasSubstr(">det / b</text>"));
  EXPECT_THAT(testing::ReadFile(o.out_dir + "/table2.md"), HasSubstr("| det@p2 (detectors.0.epe_px=8) |"));
  EXPECT_THAT(testing::ReadFile(o.out_dir + "/README.md"), HasSubstr("`figures/error_vs_sweep.svg`"));
}

// A detector comparison recorded in the config: the report writes the
// comparison table and the paired-difference figures (no Table II); an
// explicit --factor method gives Table II from the same file.
TEST(Report, DetectorFactorWritesTheComparisonTableAndFigures) {
  testing::TempDir dir;
  const std::string path = dir.File("results.h5");
  {
    ResultFile f = ResultFile::Create(path);
    RunMetadata meta;
    meta.config_yaml =
        "name: x\ndetectors: [{name: base}, {name: new}]\nmethods: [{name: m1}, {name: m2}]\n"
        "compare: {factor: detector, baseline: base, tests: [paired_t, wilcoxon], correction: holm}\n";
    f.WriteMeta(meta);
    for (int t = 0; t < 4; ++t)
      for (const char* det : {"base", "new"})
        for (const char* m : {"m1", "m2"}) {
          TaskRecord r;
          r.id = StrCat("t", t, det, m);
          r.trial_id = StrCat("s0", t, "_A_1");
          r.subject = StrCat("s0", t);
          r.detector = det;
          r.method = m;
          r.status = "ok";
          const double better = det[0] == 'n' ? 0.5 + 0.1 * t : 0;
          r.metrics = {{"gc_10px", 0.8 + 0.01 * t + 0.1 * better}, {"pixel_mpjpe_mm", 4.0 + 0.2 * t - better}};
          f.WriteTaskRecord(r);
        }
  }
  ReportOptions o;
  o.out_dir = dir.File("out");
  o.overlays = false;
  std::ostringstream log;
  WriteReport(path, o, log);
  const std::string md = testing::ReadFile(o.out_dir + "/comparison_detector.md");
  EXPECT_THAT(md, HasSubstr("Comparison of detectors: new against the baseline base per method."));
  EXPECT_THAT(md, HasSubstr("| Method |"));
  EXPECT_THAT(md, HasSubstr("| m1 | "));
  EXPECT_THAT(md, HasSubstr("p Holm (Wilcoxon)"));
  EXPECT_TRUE(fs::exists(o.out_dir + "/comparison_detector.tex"));
  EXPECT_TRUE(fs::exists(o.out_dir + "/comparison_detector.csv"));
  EXPECT_FALSE(fs::exists(o.out_dir + "/table2.md"));
  const std::string index = testing::ReadFile(o.out_dir + "/README.md");
  for (const char* f : {"comparison_detector.md", "figures/paired_differences_pixel_mpjpe_mm.svg",
                        "figures/paired_differences_gc_10px.png"}) {
    EXPECT_TRUE(fs::exists(o.out_dir + "/" + f)) << f;
    EXPECT_THAT(index, HasSubstr(std::string("`") + f + "`"));
  }
  const std::string svg = SvgText(testing::ReadFile(o.out_dir + "/figures/paired_differences_pixel_mpjpe_mm.svg"));
  EXPECT_THAT(svg, HasSubstr("new − base"));
  EXPECT_THAT(svg, HasSubstr("rows: 1 = m1; 2 = m2"));
  // The method table from the same file, on request.
  ReportOptions m = o;
  m.out_dir = dir.File("methods");
  m.factor = "method";
  m.baseline = "m1";
  WriteReportTables(path, m, log);
  EXPECT_THAT(testing::ReadFile(m.out_dir + "/table2.md"), HasSubstr("Table II: m2 against the baseline m1"));
  // Another factor without a baseline: the recorded one belongs to the detector factor.
  m.baseline.clear();
  EXPECT_THROW(WriteReportTables(path, m, log), Error);
}

// GC records of one detector "det": method a on 2 subjects (a t band over 2
// subjects would span the plot), method b on 3.
std::vector<TaskRecord> GcRecords() {
  std::vector<TaskRecord> records;
  const std::vector<std::vector<double>> a = {{0, 0.2, 0.4}, {0, 0.8, 1.0}};
  const std::vector<std::vector<double>> b = {{0, 0.5, 0.9}, {0, 0.6, 0.9}, {0, 0.55, 0.95}};
  for (const auto& [method, curves] : {std::make_pair("a", a), std::make_pair("b", b)}) {
    for (size_t k = 0; k < curves.size(); ++k) {
      TaskRecord r;
      r.id = StrCat(method, k);
      r.trial_id = StrCat("s0", k, "_A_1");
      r.subject = StrCat("s0", k);
      r.detector = "det";
      r.method = method;
      r.status = "ok";
      r.gc_curve_thresholds_px = {0, 10, 20};
      r.gc_curve = curves[k];
      records.push_back(r);
    }
  }
  return records;
}

TEST(GcCurveFigure, BelowThreeSubjectsDrawsTrialCurvesAndNoBand) {
  const std::vector<GcCurveSummary> curves = GcCurvesAcrossSubjects(GcRecords());
  const Figure fig = GcCurveFigure(curves, "det", {"a", "b"}, "0.5");
  ASSERT_EQ(fig.panels.size(), 1u);
  const Panel& p = fig.panels[0];
  // a: two thin per-trial curves (not in the legend) and its mean, no band;
  // b (3 subjects): its mean with the band.
  ASSERT_EQ(p.series.size(), 4u);
  for (int i : {0, 1}) {
    EXPECT_EQ(p.series[i].label, "");
    EXPECT_EQ(p.series[i].line_width_px, 1);
    EXPECT_TRUE(p.series[i].band_lower.empty());
  }
  EXPECT_EQ(p.series[0].y, (std::vector<double>{0, 0.2, 0.4}));
  EXPECT_EQ(p.series[2].label, "a (mean; thin: trials)");
  EXPECT_TRUE(p.series[2].band_lower.empty());
  EXPECT_EQ(p.series[3].label, "b (mean, 95% CI)");
  EXPECT_EQ(p.series[3].band_lower.size(), 3u);
  EXPECT_THAT(
      p.note,
      HasSubstr("Band: 95% CI of the mean across subjects (t). a: n < 3 subjects: curves per "
                "trial, no CI"));
  EXPECT_THAT(p.note, HasSubstr("a: 2 subject(s), 2 trial(s); b: 3 subject(s), 3 trial(s)"));
  // Drawn: the note's lines and the legend are in the SVG; between a's
  // curves, where its t band (t = 12.7 for 1 degree of freedom) would be, the
  // plot is white.
  testing::TempDir dir;
  WriteFigure(fig, dir.File("gc"));
  const std::string svg = testing::ReadFile(dir.File("gc.svg"));
  EXPECT_THAT(svg, HasSubstr(">a (mean; thin: trials)</text>"));
  const PanelLayout L = LayoutFigure(fig).at(0);
  EXPECT_GE(L.note_lines.size(), 2u);  // wrapped to the axes width
  EXPECT_THAT(SvgText(svg), HasSubstr(p.note));
  int w = 0, h = 0;
  const std::vector<unsigned char> rgb = ReadPngRgb(dir.File("gc.png"), &w, &h);
  const unsigned char* between =
      &rgb[(static_cast<size_t>(std::lround(L.PixelY(0.43))) * w + std::lround(L.PixelX(12.5))) *
           3];
  EXPECT_EQ(between[0], 255);
  EXPECT_EQ(between[1], 255);
  EXPECT_EQ(between[2], 255);
  // A detector without curves: a panel without series (the report says so).
  EXPECT_TRUE(GcCurveFigure(curves, "other", {"a", "b"}, "0.5").panels.at(0).series.empty());
}

// A camera at the origin looking along +z: (0, 0, 2) projects to the centre.
Camera TestCamera() {
  return Camera("c1", 640, 480, LensModel(), {500, 500, 319.5, 239.5}, RigidTransform());
}

TEST(OverlayCrop, HandWindowIsTheKeypointBoxWithAMarginInsideTheImage) {
  // Box 401 x 301 px: the crop is a square of 1.5 x 401 = 602 px around it.
  OverlayWindow w = HandWindow({{1000, 700}, {1401, 1001}, {1200, 850}}, 2048, 1536, 4);
  EXPECT_TRUE(w.cropped);
  EXPECT_EQ(w.width, 602);
  EXPECT_EQ(w.height, 602);
  EXPECT_EQ(w.x, 900);  // centre 1200.5 = 900 + (602 - 1) / 2
  EXPECT_EQ(w.y, 550);
  EXPECT_EQ(w.out_width, 602);  // full resolution
  EXPECT_EQ(w.out_height, 602);
  // A small box gets the minimum size, shifted inside the image at an edge;
  // points off the image and non-finite ones do not count.
  w = HandWindow({{10, 20}, {30, 25}, {5000, 20}, {NAN, 3}}, 2048, 1536, 4);
  EXPECT_EQ(w.width, kOverlayMinCropPx);
  EXPECT_EQ(w.height, kOverlayMinCropPx);
  EXPECT_EQ(w.x, 0);
  EXPECT_EQ(w.y, 0);
  // Larger than the maximum view: scaled down to it; larger than the image: cut to it.
  w = HandWindow({{0, 0}, {1999, 1499}}, 2048, 1536, 4);
  EXPECT_EQ(w.width, 2048);
  EXPECT_EQ(w.height, 1536);
  EXPECT_EQ(w.out_width, kOverlayMaxViewPx);
  EXPECT_EQ(w.out_height, 600);
  // No point in the image: the whole frame at 1/scale_down.
  w = HandWindow({{-20, 5}, {NAN, NAN}}, 2048, 1536, 4);
  EXPECT_FALSE(w.cropped);
  EXPECT_EQ(w.x, 0);
  EXPECT_EQ(w.width, 2048);
  EXPECT_EQ(w.out_width, 512);
  EXPECT_EQ(w.out_height, 384);
}

TEST(OverlayCrop, ViewIsTheCropAtFullResolutionWithTheKeypointsOnIt) {
  const Camera cam = TestCamera();
  const KeypointSet kps = KeypointSet::FromNames("k", {"a", "b"}, {{"a", "b"}});
  Reconstruction rec;
  rec.keypoints_in_world = Points3D(1, 2);
  rec.keypoints_in_world.at(0, 0) = Eigen::Vector3d(0, 0, 2);       // -> (319.5, 239.5)
  rec.keypoints_in_world.at(0, 1) = Eigen::Vector3d(0.1, 0.05, 2);  // -> (344.5, 252)
  Observations2D obs(1, 1, kps, 30);
  obs.at(0, 0, 0) = Detection2D{330, 245, 0.9};
  obs.at(0, 0, 1) = Detection2D{500, 400, 0.2};  // not confident: not drawn, not in the crop
  const std::vector<Eigen::Vector2d> points = HandPoints(cam, kps, rec, obs, 0, 0, 0.5);
  ASSERT_EQ(points.size(), 3u);  // a projected, a detected, b projected
  EXPECT_NEAR(points[1].x(), 330, 1e-9);
  EXPECT_NEAR(points[2].x(), 344.5, 1e-9);
  const OverlayWindow w = HandWindow(points, 640, 480, 4);
  ASSERT_TRUE(w.cropped);
  EXPECT_EQ(w.width, kOverlayMinCropPx);
  EXPECT_EQ(w.x, 173);  // round((319.5 + 344.5 - 319) / 2)
  EXPECT_EQ(w.y, 86);
  // A frame whose colour encodes the pixel position.
  cv::Mat frame(480, 640, CV_8UC3);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) frame.at<cv::Vec3b>(v, u) = cv::Vec3b(u % 256, v % 256, 7);
  const cv::Mat view = OverlayView(frame, w, cam, kps, rec, obs, 0, 0, 0.5, {"c1", "frame 0"});
  ASSERT_EQ(view.cols, w.width);
  ASSERT_EQ(view.rows, w.height);
  // Away from the marks: the frame's own pixel, unscaled.
  EXPECT_EQ(view.at<cv::Vec3b>(300, 310), cv::Vec3b((173 + 310) % 256, (86 + 300) % 256, 7));
  // Keypoint a's dot at its projection minus the crop's corner.
  const cv::Vec3b dot = view.at<cv::Vec3b>(cvRound(239.5 - 86), cvRound(319.5 - 173));
  EXPECT_NEAR(dot[0], 255, 40);
  EXPECT_NEAR(dot[1], 90, 40);
  EXPECT_NEAR(dot[2], 20, 40);
  // The whole-frame fallback: the frame at 1/4, and a clear error for a frame of another size.
  const cv::Mat whole =
      OverlayView(frame, WholeFrameWindow(640, 480, 4), cam, kps, rec, obs, 0, 0, 0.5, {"c1"});
  EXPECT_EQ(whole.cols, 160);
  EXPECT_EQ(whole.rows, 120);
  try {
    OverlayView(cv::Mat(100, 100, CV_8UC3), w, cam, kps, rec, obs, 0, 0, 0.5, {"c1"});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(
        e.what(),
        HasSubstr("camera 'c1': the frame is 100x100 px; expected the camera's 640x480 px"));
  }
}

}  // namespace
}  // namespace hb
