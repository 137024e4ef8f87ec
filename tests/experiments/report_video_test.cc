// Reprojection overlays of recordings on their real video frames: the video
// paths travel from data.videos through the task and data files into
// results.h5 (absolute), and `handbench report` draws on frame t of each
// camera's video; moved videos and videos whose size differs from the
// calibration give notes, not crashes. The fixture is tests/data/recordings
// (3 cameras, 640x480, 4 frames) plus MJPG videos written here whose frames
// are solid colours that differ per camera and frame.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "experiments/cli.h"
#include "experiments/report_commands.h"
#include "results/hdf5_store.h"
#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

constexpr int kFrames = 4;  // the fixture's detections have 4 frames
constexpr int kScaleDown = 2;
constexpr int kViewW = 640 / kScaleDown;
constexpr int kViewH = 480 / kScaleDown;

// The solid colour (BGR) of frame t of camera c's video: every (camera,
// frame) pair differs from every other by at least 40 in some channel.
cv::Vec3b FrameColour(int c, int t) {
  return cv::Vec3b(static_cast<uchar>(30 + 60 * t), static_cast<uchar>(50 + 70 * c),
                   static_cast<uchar>(200 - 40 * t));
}

void WriteSolidVideo(const std::string& path, int c, int width, int height, int frames = kFrames) {
  cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30, cv::Size(width, height));
  ASSERT_TRUE(w.isOpened()) << path;
  for (int t = 0; t < frames; ++t) {
    const cv::Vec3b k = FrameColour(c, t);
    w.write(cv::Mat(height, width, CV_8UC3, cv::Scalar(k[0], k[1], k[2])));
  }
}

// MJPG keeps a flat colour to a few levels; written, decoded, drawn on,
// encoded as PNG (lossless) it stays within this.
constexpr int kColourTolerance = 10;

bool Near(const cv::Vec3b& a, const cv::Vec3b& b, int tolerance = kColourTolerance) {
  for (int i = 0; i < 3; ++i)
    if (std::abs(int(a[i]) - int(b[i])) > tolerance) return false;
  return true;
}

std::string Str(const cv::Vec3b& v) {
  return "(" + std::to_string(v[0]) + ", " + std::to_string(v[1]) + ", " + std::to_string(v[2]) +
         ")";
}

int RunHandbench(std::vector<std::string> args) {
  args.insert(args.begin(), "handbench");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return RunCli(static_cast<int>(argv.size()), argv.data());
}

// Restores the working directory when it goes out of scope.
class ChangeDir {
 public:
  explicit ChangeDir(const std::string& dir) : old_(fs::current_path()) { fs::current_path(dir); }
  ~ChangeDir() { fs::current_path(old_); }

 private:
  fs::path old_;
};

// A recordings experiment in `dir` on a copy of the fixture, with a video per
// camera of the given sizes, run from inside `dir` with a relative experiment
// path (so that the stored video paths must have been made absolute).
// Returns the results file.
std::string RunFixture(const testing::TempDir& dir, const std::vector<cv::Size>& sizes,
                       const std::string& video_check = "error") {
  const std::string src = testing::SourcePath("tests/data/recordings");
  fs::copy(src + "/trial1", dir.File("trial1"), fs::copy_options::recursive);
  fs::copy(src + "/keypoints.yaml", dir.File("keypoints.yaml"));
  fs::create_directories(dir.File("trial1/videos"));
  for (int c = 0; c < 3; ++c)
    WriteSolidVideo(dir.File("trial1/videos/c" + std::to_string(c + 1) + ".avi"), c, sizes[c].width,
                    sizes[c].height);
  testing::WriteFile(
      dir.File("x.yaml"),
      "name: video_fixture\nseed: 3\n"
      "data: {source: recordings, path: ., trials: [trial1], rig_file: calibration.toml,"
      " keypoints: keypoints.yaml, fps_hz: 30, videos: \"videos/{camera}.avi\", video_check: " +
          video_check +
          "}\n"
          "detectors: [{name: csv, plugin: precomputed, format: csv, path: detections.csv,"
          " file_keypoints: [neck, head, rwrist, lwrist, hip, nose]}]\n"
          "methods: [{name: dlt, plugin: dlt}, {name: robust, plugin: robust_triangulation}]\n"
          "metrics: {gc_thresholds_px: [1, 5, 10]}\ncompare: {baseline: robust}\n");
  {
    ChangeDir cd(dir.path());
    EXPECT_EQ(RunHandbench({"run", "x.yaml", "-o", "out"}), 0);
  }
  return dir.File("out/results.h5");
}

// Whole-frame views (no crop) unless `crop`: the tests below check where the
// background shows in a view of the whole frame.
ReportSummary Report(const std::string& results, const std::string& out_dir, bool crop = false) {
  ReportOptions o;
  o.out_dir = out_dir;
  o.overlay_crop = crop;
  o.overlay_method = "dlt";
  o.overlay_frames = {0, 2};
  o.overlay_scale_down = kScaleDown;
  o.video_every_nth_frame = 1;
  std::ostringstream log;
  return WriteReport(results, o, log);
}

std::string AllNotes(const ReportSummary& s) {
  std::string all;
  for (const std::string& n : s.notes) all += n + "\n";
  return all;
}

// A pixel of camera c's view in the mosaic (3 cameras side by side).
cv::Vec3b ViewPixel(const cv::Mat& mosaic, int c, int x, int y) {
  return mosaic.at<cv::Vec3b>(y, c * kViewW + x);
}

const char* kOverlayDir = "/overlays/trial1__csv__dlt";

TEST(ReportVideo, VideoPathsAreStoredAbsoluteAndReadBack) {
  testing::TempDir dir;
  const std::string results = RunFixture(dir, {{640, 480}, {640, 480}, {640, 480}});
  const ResultFile f = ResultFile::Open(results);
  const Trial trial = f.ReadTrial("trial1");
  ASSERT_EQ(trial.video_paths.size(), 3u);
  for (int c = 0; c < 3; ++c) {
    const fs::path p(trial.video_paths[c]);
    EXPECT_TRUE(p.is_absolute()) << p;
    EXPECT_TRUE(fs::equivalent(p, dir.File("trial1/videos/c" + std::to_string(c + 1) + ".avi")))
        << p;
  }
}

TEST(ReportVideo, OverlaysAreDrawnOnFrameTOfEachCamerasVideo) {
  testing::TempDir dir;
  const std::string results = RunFixture(dir, {{640, 480}, {640, 480}, {640, 480}});
  const ReportSummary s = Report(results, dir.File("report"));
  EXPECT_THAT(AllNotes(s), HasSubstr("on video frames (data.videos"));
  EXPECT_THAT(testing::ReadFile(dir.File("report/README.md")), HasSubstr("video frames"));
  const ResultFile f = ResultFile::Open(results);
  const Trial trial = f.ReadTrial("trial1");
  const Reconstruction rec = f.ReadReconstruction("trial1", "csv", "dlt");
  for (int t : {0, 2}) {
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%06d.png", t);
    const cv::Mat mosaic = cv::imread(dir.File("report") + kOverlayDir + name, cv::IMREAD_COLOR);
    ASSERT_EQ(mosaic.cols, 3 * kViewW);
    ASSERT_EQ(mosaic.rows, kViewH);
    for (int c = 0; c < 3; ++c) {
      SCOPED_TRACE("frame " + std::to_string(t) + ", camera " + std::to_string(c));
      // The bottom corners are far from the drawn points (near the centre)
      // and from the caption (top-left): the background shows there.
      for (const cv::Point& p : {cv::Point(6, kViewH - 6), cv::Point(kViewW - 6, kViewH - 6)}) {
        const cv::Vec3b got = ViewPixel(mosaic, c, p.x, p.y);
        EXPECT_TRUE(Near(got, FrameColour(c, t)))
            << Str(got) << " vs video colour " << Str(FrameColour(c, t));
      }
      // The reconstruction's first keypoint is drawn where it projects.
      const Eigen::Vector2d q = trial.rig[c].Project(rec.keypoints_in_world.at(t, 0));
      const cv::Vec3b dot = ViewPixel(mosaic, c, cvRound((q.x() + 0.5) / kScaleDown - 0.5),
                                      cvRound((q.y() + 0.5) / kScaleDown - 0.5));
      EXPECT_TRUE(Near(dot, cv::Vec3b(255, 90, 20), 40)) << Str(dot);
    }
  }
  // The MJPG overlay video: every frame (video_every_nth_frame 1), frame t
  // on frame t of the videos. Two JPEG generations: a wider tolerance.
  cv::VideoCapture overlay(dir.File("report") + kOverlayDir + "/overlay.avi");
  ASSERT_TRUE(overlay.isOpened());
  for (int t = 0; t < kFrames; ++t) {
    cv::Mat frame;
    ASSERT_TRUE(overlay.read(frame)) << t;
    for (int c = 0; c < 3; ++c) {
      const cv::Vec3b got = ViewPixel(frame, c, 6, kViewH - 6);
      EXPECT_TRUE(Near(got, FrameColour(c, t), 16))
          << "frame " << t << " camera " << c << ": " << Str(got);
    }
  }
}

TEST(ReportVideo, OverlayViewsAreCroppedToTheHandAtFullResolution) {
  testing::TempDir dir;
  const std::string results = RunFixture(dir, {{640, 480}, {640, 480}, {640, 480}});
  const ReportSummary s = Report(results, dir.File("report"), true);
  EXPECT_THAT(AllNotes(s), HasSubstr("each view cropped to the hand keypoints at full resolution"));
  const ResultFile f = ResultFile::Open(results);
  const Trial trial = f.ReadTrial("trial1");
  const Reconstruction rec = f.ReadReconstruction("trial1", "csv", "dlt");
  const Observations2D obs = f.ReadObservations("trial1", "csv");
  const cv::Mat mosaic =
      cv::imread(dir.File("report") + kOverlayDir + "/frame_000002.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(mosaic.empty());
  std::vector<OverlayWindow> windows;
  int cell_w = 0, cell_h = 0;
  for (int c = 0; c < 3; ++c) {
    windows.push_back(HandWindow(HandPoints(trial.rig[c], trial.keypoints, rec, obs, 2, c, 0.5),
                                 640, 480, kScaleDown));
    ASSERT_TRUE(windows[c].cropped) << c;
    EXPECT_EQ(windows[c].out_width, windows[c].width);  // full resolution
    cell_w = std::max(cell_w, windows[c].out_width),
    cell_h = std::max(cell_h, windows[c].out_height);
  }
  ASSERT_EQ(mosaic.cols, 3 * cell_w);
  ASSERT_EQ(mosaic.rows, cell_h);
  for (int c = 0; c < 3; ++c) {
    SCOPED_TRACE("camera " + std::to_string(c));
    const OverlayWindow& w = windows[c];
    auto at = [&](int x, int y) { return mosaic.at<cv::Vec3b>(y, c * cell_w + x); };
    // The video frame shows in the view's bottom corners (outside the
    // keypoints' box by the margin), unscaled.
    EXPECT_TRUE(Near(at(6, w.out_height - 6), FrameColour(c, 2))) << Str(at(6, w.out_height - 6));
    EXPECT_TRUE(Near(at(w.out_width - 6, w.out_height - 6), FrameColour(c, 2)));
    // The first keypoint's dot where it projects, in crop coordinates.
    const Eigen::Vector2d q = trial.rig[c].Project(rec.keypoints_in_world.at(2, 0));
    const cv::Vec3b dot = at(cvRound(q.x() - w.x), cvRound(q.y() - w.y));
    EXPECT_TRUE(Near(dot, cv::Vec3b(255, 90, 20), 40)) << Str(dot);
  }
}

TEST(ReportVideo, MovedVideoFallsBackToBlankFramesWithANote) {
  testing::TempDir dir;
  const std::string results = RunFixture(dir, {{640, 480}, {640, 480}, {640, 480}});
  const std::string missing = ResultFile::Open(results).ReadTrial("trial1").video_paths.at(1);
  fs::rename(missing, dir.File("trial1/videos/moved.avi"));
  const ReportSummary s = Report(results, dir.File("report"));
  EXPECT_THAT(AllNotes(s), AllOf(HasSubstr("camera 'c2': video " + missing + " no longer exists"),
                                 HasSubstr("blank frames for c2")));
  const cv::Mat mosaic =
      cv::imread(dir.File("report") + kOverlayDir + "/frame_000002.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(mosaic.empty());
  EXPECT_TRUE(Near(ViewPixel(mosaic, 1, 6, kViewH - 6), cv::Vec3b(40, 40, 40), 0));
  EXPECT_TRUE(Near(ViewPixel(mosaic, 0, 6, kViewH - 6), FrameColour(0, 2)));
  EXPECT_TRUE(Near(ViewPixel(mosaic, 2, 6, kViewH - 6), FrameColour(2, 2)));
  // All videos gone: blank frames throughout, still a report.
  fs::remove_all(dir.File("trial1/videos"));
  const ReportSummary none = Report(results, dir.File("report2"));
  EXPECT_THAT(AllNotes(none),
              HasSubstr("on blank frames (none of the trial's videos could be read)"));
}

TEST(ReportVideo, ShortVideoLeavesLaterFramesBlankWithANote) {
  testing::TempDir dir;
  const std::string results = RunFixture(dir, {{640, 480}, {640, 480}, {640, 480}});
  // c1's video replaced by one with 2 of the detections' 4 frames.
  WriteSolidVideo(dir.File("trial1/videos/c1.avi"), 0, 640, 480, 2);
  const ReportSummary s = Report(results, dir.File("report"));
  EXPECT_THAT(AllNotes(s),
              AllOf(HasSubstr("camera 'c1': video "), HasSubstr("c1.avi ends after 2 frames; "),
                    HasSubstr("from frame 2 on are drawn on blank frames")));
  const std::string png = dir.File("report") + kOverlayDir;
  const cv::Mat first = cv::imread(png + "/frame_000000.png", cv::IMREAD_COLOR);
  const cv::Mat third = cv::imread(png + "/frame_000002.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(first.empty() || third.empty());
  EXPECT_TRUE(Near(ViewPixel(first, 0, 6, kViewH - 6), FrameColour(0, 0)));
  EXPECT_TRUE(Near(ViewPixel(third, 0, 6, kViewH - 6), cv::Vec3b(40, 40, 40), 0));
  EXPECT_TRUE(Near(ViewPixel(third, 1, 6, kViewH - 6), FrameColour(1, 2)));
}

TEST(ReportVideo, VideoSizesOtherThanTheCalibrationAreCroppedOrPadded) {
  testing::TempDir dir;
  // c1 larger than the calibration (cropped), c3 smaller (padded).
  const std::string results = RunFixture(dir, {{680, 500}, {640, 480}, {600, 460}}, "warn");
  const ReportSummary s = Report(results, dir.File("report"));
  EXPECT_THAT(AllNotes(s),
              AllOf(HasSubstr("camera 'c1': video "), HasSubstr("c1.avi is 680x500 px"),
                    HasSubstr("camera 'c3': video "), HasSubstr("c3.avi is 600x460 px"),
                    HasSubstr("cropped or padded")));
  const cv::Mat mosaic =
      cv::imread(dir.File("report") + kOverlayDir + "/frame_000000.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(mosaic.empty());
  EXPECT_TRUE(Near(ViewPixel(mosaic, 0, kViewW - 6, kViewH - 6), FrameColour(0, 0)));
  EXPECT_TRUE(Near(ViewPixel(mosaic, 2, 6, kViewH - 20), FrameColour(2, 0)));
  // Below row 460 and right of column 600 of camera c3: the grey padding.
  EXPECT_TRUE(Near(ViewPixel(mosaic, 2, 6, kViewH - 3), cv::Vec3b(40, 40, 40), 4));
  EXPECT_TRUE(Near(ViewPixel(mosaic, 2, kViewW - 3, kViewH / 2 + 40), cv::Vec3b(40, 40, 40), 4));
}

// Pose2Sim's demo: real mp4 videos, two of them 1080 px wide for a 1088 px
// calibration.
TEST(ReportVideo, Pose2SimDemoOverlaysOnItsVideos) {
  const std::string shared = testing::SharedDataDir();
  if (shared.empty()) GTEST_SKIP() << "../shared/data is absent";
  testing::TempDir dir;
  ASSERT_EQ(RunHandbench({"run", testing::SourcePath("experiments/configs/pose2sim_demo.yaml"),
                          "-o", dir.File("out"), "-j", "2"}),
            0);
  ReportOptions o;
  o.out_dir = dir.File("report");
  o.overlay_frames = {0, 99};
  o.overlay_video = false;
  o.overlay_scale_down = 8;
  std::ostringstream log;
  const ReportSummary s = WriteReport(dir.File("out/results.h5"), o, log);
  EXPECT_THAT(AllNotes(s),
              AllOf(HasSubstr("on video frames (data.videos"), HasSubstr("camera 'cam01': video "),
                    HasSubstr("cropped or padded")));
  EXPECT_THAT(AllNotes(s), ::testing::Not(HasSubstr("ends after")));
  for (const std::string& f : s.files) {
    if (f.find("frame_000099.png") == std::string::npos) continue;
    const cv::Mat mosaic = cv::imread(dir.File("report/" + f), cv::IMREAD_COLOR);
    ASSERT_FALSE(mosaic.empty());
    // A real frame, not the flat grey of a blank one.
    cv::Scalar mean, stddev;
    cv::meanStdDev(mosaic, mean, stddev);
    EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 30) << f;
    return;
  }
  ADD_FAILURE() << "no overlay of frame 99 written";
}

}  // namespace
}  // namespace hb
