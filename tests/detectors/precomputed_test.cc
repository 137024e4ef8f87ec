// The precomputed detector on the committed fixture (tests/data/recordings,
// written by its make_fixture.py) and, when ../shared/data is present, on
// Pose2Sim's demo (OpenPose BODY_25B with a bystander in cam01 and cam02).

#include "detectors/precomputed.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <tuple>

#include "core/error.h"
#include "core/rig_io.h"
#include "detectors/person_selection.h"
#include "tests/detectors/recordings_fixture.h"
#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

using testing::FixtureDir;
using testing::Fixture5;
using testing::FixtureRig;

// [T][J] true points of the fixture, metres.
Points3D FixtureTruth() {
  std::ifstream in(FixtureDir() + "/points3d.csv");
  std::string line;
  std::getline(in, line);  // header
  Points3D p(4, 5);
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string> c;
    while (std::getline(ss, cell, ',')) c.push_back(cell);
    p.at(std::stoi(c[0]), Fixture5().IndexOf(c[1])) =
        Eigen::Vector3d(std::stod(c[2]), std::stod(c[3]), std::stod(c[4]));
  }
  return p;
}

PrecomputedOptions FixtureOptions(const std::string& format) {
  PrecomputedOptions o;
  o.format = format;
  o.file_keypoints = {"neck", "head", "rwrist", "lwrist", "hip", "nose"};
  if (format == "openpose_json") o.path = "pose/{camera}_json";
  if (format == "mmpose_json") o.path = "mmpose/{camera}.json";
  if (format == "csv") o.path = "detections.csv";
  return o;
}

Observations2D DetectOn(const PrecomputedOptions& o, const std::string& dir = FixtureDir(),
                        const Rig& rig = FixtureRig(), int num_frames = 0) {
  DetectorInput in;
  in.rig = &rig;
  in.keypoints = &Fixture5();
  in.source_path = dir;
  in.num_frames = num_frames;
  in.fps_hz = 30;
  return PrecomputedDetector(o).Detect(in);
}

using hb::testing::ErrorOf;

// Every detection of the subject equals the true projection (the fixture
// writes 9 decimals: 1e-6 px leaves room for the rounding).
void ExpectSubject(const Observations2D& obs) {
  ASSERT_EQ(obs.num_frames(), 4);
  ASSERT_EQ(obs.num_cameras(), 3);
  const Points3D truth = FixtureTruth();
  for (int t = 0; t < 4; ++t)
    for (int c = 0; c < 3; ++c)
      for (int j = 0; j < 5; ++j) {
        SCOPED_TRACE(::testing::Message() << "t " << t << " c " << c << " j " << j);
        const Detection2D& d = obs.at(t, c, j);
        if (t == 1 && c == 1 && Fixture5().Name(j) == "lwrist") {
          EXPECT_EQ(d.confidence, 0);
          EXPECT_TRUE(std::isnan(d.u) && std::isnan(d.v));
          continue;
        }
        const Eigen::Vector2d px = FixtureRig()[c].Project(truth.at(t, j));
        EXPECT_NEAR(d.u, px.x(), 1e-6);
        EXPECT_NEAR(d.v, px.y(), 1e-6);
        EXPECT_DOUBLE_EQ(d.confidence, 0.9);
      }
}

TEST(Precomputed, OpenPoseMapsKeypointsByNameAndPicksTheSubject) {
  ExpectSubject(DetectOn(FixtureOptions("openpose_json")));
}

TEST(Precomputed, MmposeJsonVideoFile) { ExpectSubject(DetectOn(FixtureOptions("mmpose_json"))); }

TEST(Precomputed, Csv) { ExpectSubject(DetectOn(FixtureOptions("csv"))); }

TEST(Precomputed, MmposePerFrameDirectory) {
  // The per-image layout: one file per frame holding a list of instances.
  testing::TempDir dir;
  for (const std::string cam : {"c1", "c2", "c3"}) {
    std::ifstream in(FixtureDir() + "/mmpose/" + cam + ".json");
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    fs::create_directories(dir.File(cam));
    // Split the video file's frames by hand: each entry is {"frame_id": k, "instances": [...]}.
    size_t pos = 0;
    for (int k = 0; k < 4; ++k) {
      const size_t a = text.find("\"instances\": ", pos) + 13;
      size_t depth = 0, b = a;
      for (; b < text.size(); ++b) {
        if (text[b] == '[') ++depth;
        if (text[b] == ']' && --depth == 0) break;
      }
      testing::WriteFile(dir.File(cam + "/frame_" + std::to_string(k) + ".json"),
                         text.substr(a, b - a + 1));
      pos = b;
    }
  }
  PrecomputedOptions o = FixtureOptions("mmpose_json");
  o.path = "{camera}";
  ExpectSubject(DetectOn(o, dir.path()));
}

TEST(Precomputed, HighestConfidencePicksTheBystander) {
  // The bystander (c1 only) is more confident than the subject: the
  // confidence rule takes him, the cross-view rule does not.
  PrecomputedOptions o = FixtureOptions("openpose_json");
  o.person = "highest_confidence";
  const Observations2D obs = DetectOn(o);
  const Points3D truth = FixtureTruth();
  for (int t = 0; t < 4; ++t) {
    const Eigen::Vector2d px = FixtureRig()[0].Project(truth.at(t, 0));
    EXPECT_GT(std::hypot(obs.at(t, 0, 0).u - px.x(), obs.at(t, 0, 0).v - px.y()), 20);
    EXPECT_DOUBLE_EQ(obs.at(t, 0, 0).confidence, 0.95);
  }
}

TEST(Precomputed, MinConfidenceMakesDetectionsMissing) {
  PrecomputedOptions o = FixtureOptions("csv");
  o.min_confidence = 0.95;
  const Observations2D obs = DetectOn(o);
  for (const Detection2D& d : obs.data()) EXPECT_TRUE(d.IsMissing());
}

TEST(Precomputed, KeypointsAbsentFromTheFile) {
  PrecomputedOptions o = FixtureOptions("csv");
  o.file_keypoints = {"neck", "head", "rwrist", "lwrist", "pelvis", "nose"};
  EXPECT_THAT(ErrorOf([&] { DetectOn(o); }),
              AllOf(HasSubstr("not in the file's file_keypoints: hip"),
                    HasSubstr("allow_missing_keypoints")));
  o.allow_missing_keypoints = true;
  o.format = "openpose_json";
  o.path = "pose/{camera}_json";
  const Observations2D obs = DetectOn(o);
  for (int t = 0; t < 4; ++t) EXPECT_EQ(obs.at(t, 0, Fixture5().IndexOf("hip")).confidence, 0);
  EXPECT_GT(obs.at(0, 0, Fixture5().IndexOf("head")).confidence, 0);
}

TEST(Precomputed, MissingDirectoryNamesItAndWhatIsThere) {
  PrecomputedOptions o = FixtureOptions("openpose_json");
  o.path = "pose/{camera}_keypoints";
  EXPECT_THAT(ErrorOf([&] { DetectOn(o); }),
              AllOf(HasSubstr("camera 'c1'"), HasSubstr("no directory"),
                    HasSubstr("pose/c1_keypoints"), HasSubstr("holds: c1_json, c2_json, c3_json")));
  o = FixtureOptions("csv");
  o.path = "nothing.csv";
  EXPECT_THAT(ErrorOf([&] { DetectOn(o); }),
              AllOf(HasSubstr("cannot open CSV file"), HasSubstr("trial1/nothing.csv")));
}

TEST(Precomputed, CameraNamesThatAreNotTheRigs) {
  // A rig whose cameras are called cam_1.. while the files say c1..
  std::vector<Camera> cams;
  for (size_t c = 0; c < 3; ++c) {
    const Camera& k = FixtureRig()[c];
    cams.emplace_back("cam_" + std::to_string(c + 1), k.width(), k.height(), k.lens(),
                      k.intrinsics(), k.cam_from_world());
  }
  const Rig renamed(cams);
  EXPECT_THAT(ErrorOf([&] { DetectOn(FixtureOptions("openpose_json"), FixtureDir(), renamed); }),
              AllOf(HasSubstr("camera 'cam_1'"), HasSubstr("c1_json")));
  EXPECT_THAT(ErrorOf([&] { DetectOn(FixtureOptions("csv"), FixtureDir(), renamed); }),
              AllOf(HasSubstr("detections.csv:2"), HasSubstr("Unknown camera 'c1'"),
                    HasSubstr("cam_1, cam_2, cam_3")));
}

// A copy of the fixture's OpenPose files to break.
std::string CopyOpenPose(const testing::TempDir& dir) {
  fs::copy(FixtureDir() + "/pose", dir.File("pose"), fs::copy_options::recursive);
  return dir.path();
}

TEST(Precomputed, MalformedJsonNamesFileAndPosition) {
  testing::TempDir dir;
  CopyOpenPose(dir);
  testing::WriteFile(dir.File("pose/c2_json/c2.0002.json"),
                     "{\"people\": [{\"pose_keypoints_2d\": [1, 2,");
  EXPECT_THAT(ErrorOf([&] { DetectOn(FixtureOptions("openpose_json"), dir.path()); }),
              AllOf(HasSubstr("c2_json/c2.0002.json"), HasSubstr("malformed JSON at byte"),
                    HasSubstr("line 1, column")));
}

TEST(Precomputed, WrongKeypointCount) {
  testing::TempDir dir;
  CopyOpenPose(dir);
  testing::WriteFile(dir.File("pose/c3_json/c3.0001.json"),
                     "{\"people\": [{\"pose_keypoints_2d\": [1, 2, 0.5, 3, 4, 0.5]}]}");
  EXPECT_THAT(ErrorOf([&] { DetectOn(FixtureOptions("openpose_json"), dir.path()); }),
              AllOf(HasSubstr("c3.0001.json: people[0].pose_keypoints_2d has 6 numbers"),
                    HasSubstr("expected 18 (6 keypoints of file_keypoints)")));
  PrecomputedOptions o = FixtureOptions("mmpose_json");
  o.file_keypoints.pop_back();
  EXPECT_THAT(
      ErrorOf([&] { DetectOn(o); }),
      AllOf(HasSubstr("mmpose/c1.json"), HasSubstr("keypoints has 6 keypoints, expected 5")));
}

// Fixture frames t that must be empty in camera c (a, b: camera, frame).
void ExpectSubjectExcept(const Observations2D& obs, const std::set<std::pair<int, int>>& empty) {
  ASSERT_EQ(obs.num_frames(), 4);
  const Points3D truth = FixtureTruth();
  for (int t = 0; t < 4; ++t)
    for (int c = 0; c < 3; ++c)
      for (int j = 0; j < 5; ++j) {
        SCOPED_TRACE(::testing::Message() << "t " << t << " c " << c << " j " << j);
        const Detection2D& d = obs.at(t, c, j);
        if (empty.count({c, t}) || (t == 1 && c == 1 && Fixture5().Name(j) == "lwrist")) {
          EXPECT_TRUE(d.IsMissing());
          continue;
        }
        const Eigen::Vector2d px = FixtureRig()[c].Project(truth.at(t, j));
        EXPECT_NEAR(d.u, px.x(), 1e-6);
        EXPECT_NEAR(d.v, px.y(), 1e-6);
      }
}

TEST(Precomputed, OpenPoseFilesArePlacedByTheirNumber) {
  // c2 lacks its first two files, c3 its last, c1 one in the middle: each
  // leaves empty frames where it is, the other frames keep their numbers.
  testing::TempDir dir;
  CopyOpenPose(dir);
  for (const char* f : {"c2_json/c2.0000.json", "c2_json/c2.0001.json", "c3_json/c3.0003.json",
                        "c1_json/c1.0002.json"})
    fs::remove(dir.File(std::string("pose/") + f));
  DetectorInput in;
  in.rig = &FixtureRig();
  in.keypoints = &Fixture5();
  in.source_path = dir.path();
  const PrecomputedDetections d =
      PrecomputedDetector(FixtureOptions("openpose_json")).DetectWithDetails(in);
  ExpectSubjectExcept(d.observations, {{1, 0}, {1, 1}, {2, 3}, {0, 2}});
  EXPECT_EQ(d.first_frame_id, 0);
  ASSERT_EQ(d.cameras.size(), 3u);
  EXPECT_EQ(d.cameras[1].first_id, 2);
  EXPECT_EQ(d.cameras[1].frames_read, 2);
  EXPECT_EQ(d.cameras[2].last_id, 2);
  EXPECT_EQ(d.cameras[0].frames_read, 3);
  ASSERT_FALSE(d.notes.empty());
  EXPECT_THAT(d.notes[0],
              AllOf(HasSubstr("first ids spread 2 (0..2)"), HasSubstr("last ids spread 1 (2..3)"),
                    HasSubstr("c2 2..3 (2 frames)")));
}

TEST(Precomputed, OpenPoseNumberedAndUnnumberedFilesTogether) {
  testing::TempDir dir;
  CopyOpenPose(dir);
  fs::rename(dir.File("pose/c2_json/c2.0003.json"), dir.File("pose/c2_json/last.json"));
  EXPECT_THAT(ErrorOf([&] { DetectOn(FixtureOptions("openpose_json"), dir.path()); }),
              AllOf(HasSubstr("camera 'c2'"), HasSubstr("last.json has no frame number")));
}

TEST(Precomputed, TheTrialsFrameCountChecksTheEnd) {
  EXPECT_THAT(ErrorOf([&] { DetectOn(FixtureOptions("csv"), FixtureDir(), FixtureRig(), 5); }),
              HasSubstr("the detections have 4 frames"));
  EXPECT_THAT(ErrorOf([&] { DetectOn(FixtureOptions("csv"), FixtureDir(), FixtureRig(), 3); }),
              AllOf(HasSubstr("has frame id 3"), HasSubstr("detections.csv"),
                    HasSubstr("but the trial has 3 frames")));
  EXPECT_EQ(DetectOn(FixtureOptions("openpose_json"), FixtureDir(), FixtureRig(), 4).num_frames(),
            4);
}

TEST(Precomputed, CsvCamerasThatStopEarlyGetEmptyFrames) {
  testing::TempDir csv;
  testing::WriteFile(
      csv.File("d.csv"),
      "frame,camera,keypoint,u,v,confidence\n"
      "0,c1,head,1,2,0.5\n1,c1,head,3,4,0.5\n1,c2,head,5,6,0.5\n0,c3,head,7,8,0.5\n");
  PrecomputedOptions o = FixtureOptions("csv");
  o.path = "d.csv";
  const Observations2D obs = DetectOn(o, csv.path());
  ASSERT_EQ(obs.num_frames(), 2);
  const int head = Fixture5().IndexOf("head");
  EXPECT_DOUBLE_EQ(obs.at(1, 0, head).u, 3);
  EXPECT_TRUE(obs.at(0, 1, head).IsMissing());  // c2 starts at frame 1: frame 0 stays 0-based
  EXPECT_DOUBLE_EQ(obs.at(1, 1, head).u, 5);
  EXPECT_DOUBLE_EQ(obs.at(0, 2, head).v, 8);
  EXPECT_TRUE(obs.at(1, 2, head).IsMissing());
}

// MMPose video files, one per camera, with the given frame ids; keypoint j of
// camera c at frame id k is at (Px(c, j, k), Py(c, j, k)), score 0.8. The
// file order is the fixture's (neck, head, rwrist, lwrist, hip, nose).
double Px(int c, int j, long long k) { return 50 + 100 * c + 10 * j + k; }
double Py(int c, int j, long long k) { return 20 + 2 * k + j + 0.5 * c; }

std::string MmposeVideo(int c, const std::vector<long long>& ids, int num_keypoints = 6) {
  std::ostringstream s;
  s << "[";
  for (size_t i = 0; i < ids.size(); ++i) {
    s << (i ? ", " : "") << "{\"frame_id\": " << ids[i] << ", \"instances\": [{\"keypoints\": [";
    for (int j = 0; j < num_keypoints; ++j)
      s << (j ? ", " : "") << "[" << Px(c, j, ids[i]) << ", " << Py(c, j, ids[i]) << "]";
    s << "], \"keypoint_scores\": [";
    for (int j = 0; j < num_keypoints; ++j) s << (j ? ", " : "") << 0.8;
    s << "]}]}";
  }
  s << "]";
  return s.str();
}

void WriteMmpose(const testing::TempDir& dir, const std::vector<std::vector<long long>>& ids,
                 int num_keypoints = 6) {
  for (int c = 0; c < 3; ++c)
    testing::WriteFile(dir.File("c" + std::to_string(c + 1) + ".json"),
                       MmposeVideo(c, ids[c], num_keypoints));
}

PrecomputedDetections DetectMmpose(const testing::TempDir& dir, int num_frames = 0,
                                   const KeypointSet& set = Fixture5(),
                                   PrecomputedOptions o = FixtureOptions("mmpose_json")) {
  o.path = "{camera}.json";
  DetectorInput in;
  in.rig = &FixtureRig();
  in.keypoints = &set;
  in.source_path = dir.path();
  in.num_frames = num_frames;
  return PrecomputedDetector(o).DetectWithDetails(in);
}

TEST(Precomputed, MmposeFrameIdsShareOneAxisOverTheCameras) {
  // c2's ids start at 4 while c1's and c3's start at 1 (the demos count from
  // 1); c1 starts at 2 and skips 3, c3 stops at 5. Frame t is id t + 1 in
  // every camera.
  testing::TempDir dir;
  WriteMmpose(dir, {{2, 4, 5, 6}, {4, 5, 6}, {1, 2, 3, 4, 5}});
  const PrecomputedDetections d = DetectMmpose(dir);
  const Observations2D& obs = d.observations;
  ASSERT_EQ(obs.num_frames(), 6);
  EXPECT_EQ(d.first_frame_id, 1);
  const std::vector<std::string> file = FixtureOptions("mmpose_json").file_keypoints;
  const std::set<std::pair<int, long long>> absent = {{0, 1}, {0, 3}, {1, 1},
                                                      {1, 2}, {1, 3}, {2, 6}};
  for (int t = 0; t < 6; ++t)
    for (int c = 0; c < 3; ++c)
      for (int j = 0; j < 5; ++j) {
        SCOPED_TRACE(::testing::Message() << "t " << t << " c " << c << " j " << j);
        const long long id = t + 1;
        const Detection2D& x = obs.at(t, c, j);
        if (absent.count({c, id})) {
          EXPECT_TRUE(x.IsMissing());
          continue;
        }
        const int f = static_cast<int>(std::find(file.begin(), file.end(), Fixture5().Name(j)) -
                                       file.begin());
        EXPECT_DOUBLE_EQ(x.u, Px(c, f, id));
        EXPECT_DOUBLE_EQ(x.v, Py(c, f, id));
        EXPECT_DOUBLE_EQ(x.confidence, 0.8);
      }
  ASSERT_EQ(d.cameras.size(), 3u);
  EXPECT_EQ(d.cameras[1].first_id, 4);
  EXPECT_EQ(d.cameras[1].last_id, 6);
  EXPECT_EQ(d.cameras[0].frames_read, 4);
  ASSERT_EQ(d.notes.size(), 1u);  // no zero-coordinate line for MMPose
  EXPECT_THAT(d.notes[0],
              AllOf(HasSubstr("frame 0 is id 1"), HasSubstr("first ids spread 3 (1..4)"),
                    HasSubstr("last ids spread 1 (5..6)"),
                    HasSubstr("c1 2..6 (4 frames), c2 4..6 (3 frames), c3 1..5 (5 frames)")));
  // The trial's frame count checks the end.
  EXPECT_EQ(DetectMmpose(dir, 6).observations.num_frames(), 6);
  EXPECT_THAT(ErrorOf([&] { DetectMmpose(dir, 5); }),
              AllOf(HasSubstr("camera 'c1' has frame id 6"), HasSubstr("c1.json"),
                    HasSubstr("frame 0 is id 1"), HasSubstr("the trial has 5 frames")));
  EXPECT_THAT(ErrorOf([&] { DetectMmpose(dir, 7); }), HasSubstr("the detections have 6 frames"));
}

TEST(Precomputed, MmposeFrameIdsThatRepeatOrGoBackAreErrors) {
  testing::TempDir dir;
  WriteMmpose(dir, {{1, 2, 3}, {1, 2, 2, 3}, {1, 2, 3}});
  EXPECT_THAT(ErrorOf([&] { DetectMmpose(dir); }),
              AllOf(HasSubstr("c2.json: frame entry 2: frame_id 2 repeats the previous entry's")));
  WriteMmpose(dir, {{1, 2, 3}, {1, 2, 3}, {1, 3, 2}});
  EXPECT_THAT(
      ErrorOf([&] { DetectMmpose(dir); }),
      HasSubstr("c3.json: frame entry 2: frame_id 2 is smaller than the previous entry's 3"));
  // An entry without frame_id among entries with one.
  WriteMmpose(dir, {{1, 2, 3}, {1, 2, 3}, {1, 2, 3}});
  testing::WriteFile(dir.File("c1.json"),
                     "[{\"frame_id\": 1, \"instances\": []}, {\"instances\": []}]");
  EXPECT_THAT(ErrorOf([&] { DetectMmpose(dir); }),
              AllOf(HasSubstr("c1.json: frame entry 1 has no frame_id but entry 0 has one")));
  testing::WriteFile(dir.File("c1.json"), "[]");
  EXPECT_THAT(ErrorOf([&] { DetectMmpose(dir); }), HasSubstr("c1.json: no frames"));
}

TEST(Precomputed, AnAbsurdFrameIdIsAnErrorNotAnAllocation) {
  testing::TempDir dir;
  // Beyond any frame id (kMaxFrameId, core/input_limits.h): refused as read.
  WriteMmpose(dir, {{1, 2}, {1, 2}, {1, 2000000000}});
  EXPECT_THAT(ErrorOf([&] { DetectMmpose(dir); }),
              AllOf(HasSubstr("c3.json: frame entry 1: frame_id = 2000000000"),
                    HasSubstr("expected a frame id")));
  // A valid id, but more frames than a trial may have: refused before allocating.
  WriteMmpose(dir, {{1, 2}, {1, 2}, {1, 50000000}});
  EXPECT_THAT(ErrorOf([&] { DetectMmpose(dir); }),
              AllOf(HasSubstr("camera 'c3' has frame id 50000000"), HasSubstr("frames at most")));
}

TEST(Precomputed, BadCsvRows) {
  testing::TempDir dir;
  PrecomputedOptions o = FixtureOptions("csv");
  o.path = "d.csv";
  auto error_for = [&](const std::string& text) {
    testing::WriteFile(dir.File("d.csv"), text);
    return ErrorOf([&] { DetectOn(o, dir.path()); });
  };
  const std::string header = "frame,camera,keypoint,u,v,confidence\n";
  EXPECT_THAT(error_for("frame,camera,u,v,confidence\n"), HasSubstr("lacks the column 'keypoint'"));
  EXPECT_THAT(error_for(header + "0,c1,head,1,x2,0.5\n"),
              AllOf(HasSubstr("d.csv:2"), HasSubstr("column v = 'x2' is not a number")));
  EXPECT_THAT(error_for(header + "0,c1,elbow,1,2,0.5\n"),
              AllOf(HasSubstr("d.csv:2"), HasSubstr("Unknown keypoint 'elbow'")));
  EXPECT_THAT(error_for(header + "0,c1,head,1,2,1.5\n"), HasSubstr("d.csv:2: confidence = 1.5"));
  EXPECT_THAT(error_for(header + "0,c1,head,1,2,0.5\n0,c1,head,1,2,0.5\n"),
              HasSubstr("d.csv:3: a second row for frame 0, camera c1, keypoint head"));
  EXPECT_THAT(error_for(header + "-1,c1,head,1,2,0.5\n"), HasSubstr("expected a frame index"));
  EXPECT_THAT(error_for(header + "0,c1,head,1,2,0.5\n"), HasSubstr("no rows for camera 'c2'"));
}

TEST(Precomputed, OptionsAreChecked) {
  PrecomputedOptions o;
  o.layout = "body_52";
  EXPECT_THAT(ErrorOf([&] { o.Check(); }), HasSubstr("layout = 'body_52'"));
  o = PrecomputedOptions();
  o.person = "tallest";
  EXPECT_THAT(ErrorOf([&] { o.Check(); }), HasSubstr("person"));
  EXPECT_EQ(PrecomputedLayout("body_25b").size(), 25u);
  EXPECT_EQ(PrecomputedLayout("coco_17").size(), 17u);
  EXPECT_EQ(PrecomputedLayout("hand_21"), KeypointSet::Builtin("hand_21").names());
  EXPECT_EQ(PrecomputedLayout("coco_wholebody_133").size(), 133u);
  EXPECT_EQ(PrecomputedLayout("halpe_136")[115], "right_hand_root");
  o = PrecomputedOptions();
  o.hand_side = "both";
  EXPECT_THAT(ErrorOf([&] { o.Check(); }), HasSubstr("hand_side"));
}

// One OpenPose file per camera and frame, one person; point j of camera c in
// frame t at (Px(c, j, t), Py(c, j, t)), confidence 0.7, except `points`.
void WriteOpenPose(const testing::TempDir& dir, int frames,
                   const std::map<std::tuple<int, int, int>, std::string>& points) {
  for (int c = 0; c < 3; ++c) {
    const std::string cam = "c" + std::to_string(c + 1);
    fs::create_directories(dir.File(cam));
    for (int t = 0; t < frames; ++t) {
      std::ostringstream s;
      s << "{\"people\": [{\"pose_keypoints_2d\": [";
      for (int j = 0; j < 6; ++j) {
        const auto it = points.find({c, t, j});
        s << (j ? ", " : "");
        if (it != points.end())
          s << it->second;
        else
          s << Px(c, j, t) << ", " << Py(c, j, t) << ", 0.7";
      }
      s << "]}]}";
      testing::WriteFile(
          dir.File(cam + "/" + cam + "_00000000000" + std::to_string(t) + "_keypoints.json"),
          s.str());
    }
  }
}

TEST(Precomputed, OpenPosePointsWithOneZeroCoordinateAreMissing) {
  // File order neck, head, rwrist, lwrist, hip, nose: j = 1 is head, 3 lwrist.
  testing::TempDir dir;
  WriteOpenPose(dir, 2,
                {{{0, 0, 1}, "0, 123.5, 0.8"},
                 {{0, 1, 3}, "66, 0, 0.5"},
                 {{2, 1, 1}, "0, 0, 0"},
                 {{1, 0, 3}, "0.25, 40, 0.6"}});
  PrecomputedOptions o = FixtureOptions("openpose_json");
  o.path = "{camera}";
  DetectorInput in;
  in.rig = &FixtureRig();
  in.keypoints = &Fixture5();
  in.source_path = dir.path();
  const PrecomputedDetections d = PrecomputedDetector(o).DetectWithDetails(in);
  const Observations2D& obs = d.observations;
  const int head = Fixture5().IndexOf("head"), lwrist = Fixture5().IndexOf("lwrist");
  EXPECT_TRUE(obs.at(0, 0, head).IsMissing());
  EXPECT_EQ(obs.at(0, 0, head).confidence, 0);
  EXPECT_TRUE(obs.at(1, 0, lwrist).IsMissing());
  EXPECT_TRUE(obs.at(1, 2, head).IsMissing());
  // Near zero is not zero; the other points are as written.
  EXPECT_DOUBLE_EQ(obs.at(0, 1, lwrist).u, 0.25);
  EXPECT_DOUBLE_EQ(obs.at(1, 0, head).u, Px(0, 1, 1));
  EXPECT_DOUBLE_EQ(obs.at(0, 0, lwrist).confidence, 0.7);
  ASSERT_EQ(d.cameras.size(), 3u);
  EXPECT_EQ(d.cameras[0].zero_coordinate_points, 2);
  EXPECT_EQ(d.cameras[1].zero_coordinate_points, 0);
  EXPECT_EQ(d.cameras[2].zero_coordinate_points, 0);  // (0, 0, 0): ordinary missing point
  ASSERT_EQ(d.notes.size(), 2u);
  EXPECT_THAT(d.notes[1], AllOf(HasSubstr("x = 0 or y = 0"), HasSubstr("c1 2, c2 0, c3 0")));
}

// The OpenPose reader parses with simdjson and leaves the files simdjson
// refuses to nlohmann::json: a UTF-8 byte-order mark and an integer beyond 64
// bits (simdjson refuses both), and on either path text beyond ASCII, an
// escaped key, a repeated key (the last counts, as in json::parse), exponents,
// "-0", other whitespace read as json::parse reads them.
TEST(Precomputed, OpenPoseFilesBeyondTheFastPathReadTheSame) {
  testing::TempDir plain, other;
  WriteOpenPose(plain, 2, {{{0, 0, 1}, "12, 34.5, 1"}, {{0, 1, 2}, "-0, 7, 0.5"}});
  WriteOpenPose(other, 2, {{{0, 0, 1}, "1.2e1, 345E-1, 1.0"}, {{0, 1, 2}, "0, 70e-1, 5e-1"}});
  const auto rewrite = [&](const std::string& file, const std::string& from,
                           const std::string& to, const std::string& prefix = "") {
    std::ifstream in(file);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (size_t pos = text.find(from); pos != std::string::npos; pos = text.find(from, pos + to.size()))
      text.replace(pos, from.size(), to);
    testing::WriteFile(file, prefix + text);
  };
  const std::string c2 = other.File("c2/c2_000000000000_keypoints.json");
  rewrite(c2, "{\"people\": [",
          "{\"version\": \"caf\xC3\xA9\", \"peo\\u0070le\": 1, \"people\": [", "\xEF\xBB\xBF");
  rewrite(c2, "{\"pose_keypoints_2d\": [",
          "{\"pose_keypoints_2d\": \"x\", \"pose_keypoints_2d\": [");
  rewrite(other.File("c3/c3_000000000001_keypoints.json"), ", ", ",\n\t\r ");
  // The same odd keys in a file simdjson takes, and a 100-bit integer in one it refuses.
  const std::string c3 = other.File("c3/c3_000000000000_keypoints.json");
  rewrite(c3, "{\"people\": [", "{\"people\": 0, \"v\": \"caf\xC3\xA9\", \"peo\\u0070le\": [");
  rewrite(c3, "{\"pose_keypoints_2d\": [",
          "{\"pose_keypoints_2d\": [1, 2], \"pose_keypoints_2d\": [");
  rewrite(other.File("c1/c1_000000000001_keypoints.json"), "{\"people\": [",
          "{\"version\": 1267650600228229401496703205376, \"people\": [");
  PrecomputedOptions o = FixtureOptions("openpose_json");
  o.path = "{camera}";
  DetectorInput in;
  in.rig = &FixtureRig();
  in.keypoints = &Fixture5();
  in.source_path = plain.path();
  const PrecomputedDetections a = PrecomputedDetector(o).DetectWithDetails(in);
  in.source_path = other.path();
  const PrecomputedDetections b = PrecomputedDetector(o).DetectWithDetails(in);
  ASSERT_EQ(a.observations.num_frames(), 2);
  ASSERT_EQ(b.observations.num_frames(), 2);
  for (int t = 0; t < 2; ++t)
    for (int c = 0; c < 3; ++c)
      for (int j = 0; j < Fixture5().size(); ++j) {
        const Detection2D& da = a.observations.at(t, c, j);
        const Detection2D& db = b.observations.at(t, c, j);
        EXPECT_EQ(da.IsMissing(), db.IsMissing()) << t << " " << c << " " << j;
        if (!da.IsMissing()) {
          EXPECT_TRUE(da.u == db.u && da.v == db.v && da.confidence == db.confidence)
              << t << " " << c << " " << j;
        }
      }
  EXPECT_EQ(a.notes, b.notes);
  EXPECT_DOUBLE_EQ(a.observations.at(0, 0, Fixture5().IndexOf("head")).u, 12);
}

// A person of 133 (or 136) keypoints in each camera's MMPose file: keypoint j
// of camera c at frame id k at (Px(c, j, k), Py(c, j, k)).
TEST(Precomputed, WholeBodyMmposeFilesLoadWithTheBuiltInNames) {
  testing::TempDir dir;
  WriteMmpose(dir, {{0, 1}, {0, 1}, {0, 1}}, 133);
  PrecomputedOptions o = FixtureOptions("mmpose_json");
  o.file_keypoints.clear();
  // The experiment's set is the whole-body set itself (layout "").
  const KeypointSet& wb = KeypointSet::Builtin("coco_wholebody_133");
  const Observations2D all = DetectMmpose(dir, 0, wb, o).observations;
  ASSERT_EQ(all.num_keypoints(), 133);
  EXPECT_DOUBLE_EQ(all.at(1, 2, 91).u, Px(2, 91, 1));
  EXPECT_DOUBLE_EQ(all.at(1, 2, 132).v, Py(2, 132, 1));
  // layout: coco_wholebody_133 feeds hand_21 from the right hand (112..132)
  // or, with hand_side: left, the left one (91..111).
  o.layout = "coco_wholebody_133";
  const KeypointSet& hand = KeypointSet::Builtin("hand_21");
  const Observations2D right = DetectMmpose(dir, 0, hand, o).observations;
  for (int j = 0; j < 21; ++j) EXPECT_DOUBLE_EQ(right.at(1, 0, j).u, Px(0, 112 + j, 1)) << j;
  o.hand_side = "left";
  const Observations2D left = DetectMmpose(dir, 0, hand, o).observations;
  for (int j = 0; j < 21; ++j) EXPECT_DOUBLE_EQ(left.at(0, 1, j).u, Px(1, 91 + j, 0)) << j;
  // arm_hand_28: the hand from the file, the 7 arm markers are not in it.
  o.hand_side = "right";
  const KeypointSet& arm_hand = KeypointSet::ArmHand28();
  EXPECT_THAT(
      ErrorOf([&] { DetectMmpose(dir, 0, arm_hand, o); }),
      AllOf(HasSubstr("sternum, clavicle, shoulder"), HasSubstr("allow_missing_keypoints")));
  o.allow_missing_keypoints = true;
  const Observations2D ah = DetectMmpose(dir, 0, arm_hand, o).observations;
  EXPECT_TRUE(ah.at(0, 0, arm_hand.IndexOf("shoulder")).IsMissing());
  EXPECT_DOUBLE_EQ(ah.at(0, 0, arm_hand.IndexOf("wrist")).u, Px(0, 112, 0));
  EXPECT_DOUBLE_EQ(ah.at(0, 0, arm_hand.IndexOf("little_tip")).u, Px(0, 132, 0));
  // Halpe: the right hand is 115..135; a 133-keypoint file is the wrong size.
  o.layout = "halpe_136";
  EXPECT_THAT(ErrorOf([&] { DetectMmpose(dir, 0, hand, o); }),
              HasSubstr("keypoints has 133 keypoints, expected 136 (layout halpe_136)"));
  WriteMmpose(dir, {{0, 1}, {0, 1}, {0, 1}}, 136);
  const Observations2D halpe = DetectMmpose(dir, 0, hand, o).observations;
  EXPECT_DOUBLE_EQ(halpe.at(1, 1, 0).u, Px(1, 115, 1));
}

TEST(PersonSelection, EpipolarDistanceIsZeroForTheSamePointAndGrowsOffIt) {
  const Rig& rig = FixtureRig();
  const Eigen::Vector3d p(0.1, 0.05, 1.2);
  const double same =
      SymmetricEpipolarDistance(rig[0], rig[0].Project(p), rig[1], rig[1].Project(p));
  EXPECT_LT(same, 1e-9);
  const Eigen::Vector2d off = rig[1].Project(p) + Eigen::Vector2d(0, 10);
  const double d = SymmetricEpipolarDistance(rig[0], rig[0].Project(p), rig[1], off);
  // 10 px at f = 500 px is about 0.02 rad, less its component along the epipolar line.
  EXPECT_GT(d, 1e-3);
  EXPECT_LT(d, 0.05);
}

// Pose2Sim's demo: its rig names cam_01.., its files cam01..
Rig DemoRig(const std::string& demo) {
  const Rig rig = ReadRig(demo + "/calibration/Calib_qualisys.toml");
  std::vector<Camera> cams;
  for (size_t c = 0; c < rig.size(); ++c) {
    const Camera& k = rig[c];
    cams.emplace_back("cam0" + std::to_string(c + 1), k.width(), k.height(), k.lens(),
                      k.intrinsics(), k.cam_from_world());
  }
  return Rig(cams);
}

TEST(Precomputed, Pose2SimDemoPicksThePersonTheOtherViewsSee) {
  const std::string shared = testing::SharedDataDir();
  if (shared.empty()) GTEST_SKIP() << "../shared/data is absent";
  const std::string demo = shared + "/pose2sim_demo";
  const Rig rig = DemoRig(demo);
  std::vector<std::string> names = PrecomputedLayout("body_25b");
  const KeypointSet body("body_25b", names, {});
  PrecomputedOptions o;
  o.path = "pose/{camera}_json";
  o.layout = "body_25b";
  DetectorInput in;
  in.rig = &rig;
  in.keypoints = &body;
  in.source_path = demo;
  in.fps_hz = 60;
  const Observations2D cross = PrecomputedDetector(o).Detect(in);
  ASSERT_EQ(cross.num_frames(), 100);
  ASSERT_EQ(cross.num_cameras(), 4);
  // Median symmetric epipolar distance of frame t between cameras a and b.
  auto median_distance = [&](const Observations2D& obs, int t, int a, int b) {
    std::vector<double> d;
    for (int j = 0; j < body.size(); ++j) {
      const Detection2D& x = obs.at(t, a, j);
      const Detection2D& y = obs.at(t, b, j);
      if (x.confidence < 0.3 || y.confidence < 0.3) continue;
      d.push_back(SymmetricEpipolarDistance(rig[a], {x.u, x.v}, rig[b], {y.u, y.v}));
    }
    if (d.size() < 5) return 1.0;
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    return d[d.size() / 2];
  };
  // The person chosen in cam01 and cam02 lies near the epipolar lines of the
  // only person cam03 and cam04 see. The demo's calibration and detections
  // agree to 2-17 mrad (median; 4-28 px at f = 1680 px), the bystander
  // stands metres off them: 25 mrad separates the two.
  int frames_ok = 0;
  for (int t = 0; t < 100; ++t) {
    bool ok = true;
    for (int a : {0, 1})
      for (int b : {2, 3}) ok = ok && median_distance(cross, t, a, b) < 25e-3;
    frames_ok += ok;
  }
  EXPECT_EQ(frames_ok, 100);
  // Where the highest-confidence rule chooses differently (it takes the
  // bystander), its choice is further off the other views.
  o.person = "highest_confidence";
  const Observations2D conf = PrecomputedDetector(o).Detect(in);
  int differ = 0;
  for (int t = 0; t < 100; ++t)
    for (int c : {0, 1}) {
      bool same = true;
      for (int j = 0; j < body.size(); ++j)
        same = same && (conf.at(t, c, j).u == cross.at(t, c, j).u ||
                        (std::isnan(conf.at(t, c, j).u) && std::isnan(cross.at(t, c, j).u)));
      if (same) continue;
      ++differ;
      EXPECT_GT(median_distance(conf, t, c, 2) + median_distance(conf, t, c, 3),
                2 * (median_distance(cross, t, c, 2) + median_distance(cross, t, c, 3)))
          << "frame " << t << " camera " << c;
    }
  std::cout << "Pose2Sim demo: highest_confidence differs from cross_view in " << differ
            << " of 200 cam01/cam02 frames\n";
  EXPECT_GE(differ, 1);
}

TEST(Precomputed, Pose2SimDemoDropsTheNosePointsAtXZero) {
  // cam01 files 4-8 and 15 put the subject's Nose at x = 0 with confidence
  // 0.65-0.69; triangulated, it lands 2.2 m from the body.
  const std::string shared = testing::SharedDataDir();
  if (shared.empty()) GTEST_SKIP() << "../shared/data is absent";
  const std::string demo = shared + "/pose2sim_demo";
  const Rig rig = DemoRig(demo);
  const KeypointSet body("body_25b", PrecomputedLayout("body_25b"), {});
  PrecomputedOptions o;
  o.path = "pose/{camera}_json";
  o.layout = "body_25b";
  DetectorInput in;
  in.rig = &rig;
  in.keypoints = &body;
  in.source_path = demo;
  in.fps_hz = 60;
  const PrecomputedDetections d = PrecomputedDetector(o).DetectWithDetails(in);
  ASSERT_EQ(d.cameras.size(), 4u);
  EXPECT_EQ(d.cameras[0].zero_coordinate_points, 6);
  for (int c = 1; c < 4; ++c) EXPECT_EQ(d.cameras[c].zero_coordinate_points, 0);
  EXPECT_EQ(d.first_frame_id, 0);
  const int nose = body.IndexOf("Nose");
  for (int t : {4, 5, 6, 7, 8, 15}) EXPECT_TRUE(d.observations.at(t, 0, nose).IsMissing()) << t;
  for (const Detection2D& x : d.observations.data())
    EXPECT_TRUE(x.IsMissing() || (x.u != 0 && x.v != 0));
  EXPECT_THAT(d.notes[1], HasSubstr("cam01 6, cam02 0, cam03 0, cam04 0"));
}

}  // namespace
}  // namespace hb
