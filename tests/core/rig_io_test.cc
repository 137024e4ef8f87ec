#include "core/rig_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using testing::TempDir;

using hb::testing::ErrorOf;

std::string Fixture(const std::string& name) {
  return testing::SourcePath("tests/data/rigs/" + name);
}

std::string Pose2SimToml() {
  const std::string dir = testing::SharedDataDir();
  if (dir.empty()) return "";
  const std::string path = dir + "/pose2sim_demo/calibration/Calib_qualisys.toml";
  return fs::exists(path) ? path : "";
}

// Runs a Python script with Debian's interpreter. The script exits with 77
// when it cannot import what it needs, and the test then skips.
constexpr int kPythonSkip = 77;
int RunPython(const TempDir& tmp, const std::string& imports, const std::string& body,
              const std::string& args, std::string* out) {
  const std::string script = "import sys\ntry:\n    import " + imports +
                             "\nexcept ImportError:\n    sys.exit(77)\n" + body;
  testing::WriteFile(tmp.File("check.py"), script);
  return testing::RunCommand("/usr/bin/python3 " + tmp.File("check.py") + " " + args, out);
}

// A rig of the given mrcal models with awkward (non-short-decimal) numbers and
// random poses, so that a lossy writer would show.
Rig ExampleRig(const std::vector<std::string>& lens_names, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Camera> cameras;
  for (size_t i = 0; i < lens_names.size(); ++i) {
    const LensModel lens = LensModel::FromName(lens_names[i]);
    std::vector<double> in = {1500 + 100 * u(rng), 1500 + 100 * u(rng), 1023.5 + 10 * u(rng),
                              767.5 + 10 * u(rng)};
    for (int k = 4; k < lens.NumParams(); ++k) in.push_back(0.01 * u(rng) / 3);
    const RigidTransform cam_from_world(Eigen::Vector3d(u(rng), u(rng), u(rng)),
                                        Eigen::Vector3d(u(rng), u(rng), 3 + u(rng)));
    cameras.emplace_back("cam_" + std::to_string(i + 1), 2048, 1536, lens, in, cam_from_world);
  }
  return Rig(std::move(cameras));
}

const std::vector<std::string> kAllModels = {
    "PINHOLE", "OPENCV4", "OPENCV5", "OPENCV8", "OPENCV12", "CAHVOR", "STEREOGRAPHIC",
    "LENSMODEL_SPLINED_STEREOGRAPHIC_order=3_Nx=11_Ny=8_fov_x_deg=120"};
const std::vector<std::string> kOpenCvModels = {"PINHOLE", "OPENCV4", "OPENCV5", "OPENCV8",
                                                "OPENCV12"};

// Bit-identical cameras (names, sizes, models, intrinsics, rt).
void ExpectSameRig(const Rig& a, const Rig& b) {
  ASSERT_EQ(a.Names(), b.Names());
  for (size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE(a[i].name());
    EXPECT_EQ(a[i].width(), b[i].width());
    EXPECT_EQ(a[i].height(), b[i].height());
    EXPECT_EQ(a[i].lens().Name(), b[i].lens().Name());
    EXPECT_EQ(a[i].intrinsics(), b[i].intrinsics());
    EXPECT_EQ(a[i].cam_from_world().r(), b[i].cam_from_world().r());
    EXPECT_EQ(a[i].cam_from_world().t(), b[i].cam_from_world().t());
  }
}

// ---------------------------------------------------------------------------
// Format names and detection
// ---------------------------------------------------------------------------

TEST(RigFormat, NamesAndDetection) {
  for (const std::string& name : RigFormatNames())
    EXPECT_EQ(RigFormatName(RigFormatFromName(name)), name);
  const std::string msg = ErrorOf([] { RigFormatFromName("tomll"); });
  EXPECT_THAT(msg, HasSubstr("Unknown rig format 'tomll'"));
  EXPECT_THAT(msg, HasSubstr("Did you mean 'toml'?"));
  EXPECT_THAT(msg, HasSubstr("Known: auto, mrcal, opencv, toml"));

  EXPECT_EQ(DetectRigFormat("a/b.cameramodel"), RigFormat::kMrcal);
  EXPECT_EQ(DetectRigFormat("calibration.TOML"), RigFormat::kToml);
  EXPECT_EQ(DetectRigFormat("rig.yml"), RigFormat::kOpenCvYaml);
  EXPECT_EQ(DetectRigFormat("rig.yaml"), RigFormat::kOpenCvYaml);
  EXPECT_EQ(DetectRigFormat(Fixture("mrcal_dir")), RigFormat::kMrcal);
  EXPECT_EQ(DetectRigFormat("/nonexistent/new_rig_dir"), RigFormat::kMrcal);

  const std::string bad = ErrorOf([] { DetectRigFormat("rig.json"); });
  EXPECT_THAT(bad, HasSubstr("rig.json: cannot tell the rig format"));
  EXPECT_THAT(bad, HasSubstr("extension .json"));
  EXPECT_THAT(bad, HasSubstr(".toml"));
  TempDir tmp;
  testing::WriteFile(tmp.File("noext"), "x");
  EXPECT_THAT(ErrorOf([&] { ReadRig(tmp.File("noext")); }),
              HasSubstr("an existing file without extension"));
}

// ---------------------------------------------------------------------------
// Round trips and conversions
// ---------------------------------------------------------------------------

TEST(RigIo, MrcalDirectoryRoundTripAllModels) {
  TempDir tmp;
  const Rig rig = ExampleRig(kAllModels, 1);
  const std::string dir = tmp.File("rig");
  WriteRig(rig, dir);
  for (const Camera& c : rig.cameras()) EXPECT_TRUE(fs::exists(dir + "/" + c.name() + ".cameramodel"));
  ExpectSameRig(ReadRig(dir), rig);
  ExpectSameRig(ReadRig(dir, RigFormat::kMrcal), rig);
  // Rewriting the same rig into the same directory is fine.
  WriteRig(rig, dir);
  ExpectSameRig(ReadRig(dir), rig);
}

TEST(RigIo, MrcalSingleFile) {
  TempDir tmp;
  const Rig rig = ExampleRig({"OPENCV8"}, 2);
  const std::string path = tmp.File("cam_1.cameramodel");
  WriteRig(rig, path);
  ExpectSameRig(ReadRig(path), rig);
  // The camera's name is the file stem.
  fs::copy_file(path, tmp.File("front.cameramodel"));
  EXPECT_EQ(ReadRig(tmp.File("front.cameramodel"))[0].name(), "front");

  const std::string msg = ErrorOf([&] { WriteRig(ExampleRig({"PINHOLE", "OPENCV4"}, 3), tmp.File("two.cameramodel")); });
  EXPECT_THAT(msg, HasSubstr("two.cameramodel: a .cameramodel file holds one camera"));
  EXPECT_THAT(msg, HasSubstr("write to a directory"));
}

TEST(RigIo, MrcalDirectoryOrderAndStaleFiles) {
  // Natural file-name order: cam_2 before cam_10.
  TempDir tmp;
  std::vector<Camera> cams;
  for (int i : {1, 2, 10}) {
    cams.emplace_back("cam_" + std::to_string(i), 640, 480, LensModel(),
                      std::vector<double>{500, 500, 319.5, 239.5}, RigidTransform());
  }
  WriteRig(Rig(cams), tmp.File("rig"));
  EXPECT_EQ(ReadRig(tmp.File("rig")).Names(), (std::vector<std::string>{"cam_1", "cam_2", "cam_10"}));
  // A directory already holding another camera is not silently mixed in.
  const std::string msg = ErrorOf([&] { WriteRig(Rig({cams[0]}), tmp.File("rig")); });
  EXPECT_THAT(msg, HasSubstr("already holds cam_10.cameramodel"));
  EXPECT_THAT(msg, HasSubstr("not a camera of this rig"));
}

TEST(RigIo, MrcalFixtureDirectory) {
  const Rig rig = ReadRig(Fixture("mrcal_dir"));
  ASSERT_EQ(rig.Names(), (std::vector<std::string>{"left", "right"}));
  EXPECT_EQ(rig[0].lens().Name(), "LENSMODEL_OPENCV8");
  EXPECT_EQ(rig[0].intrinsics()[1], 1801.25);
  EXPECT_EQ(rig[0].intrinsics()[11], 0.0004);
  EXPECT_EQ(rig[1].lens().Name(), "LENSMODEL_PINHOLE");
  EXPECT_EQ(rig[1].width(), 2048);
  EXPECT_EQ(rig[1].height(), 1536);
  // extrinsics are rt_cam_ref = cam_from_world.
  EXPECT_EQ(rig[1].cam_from_world().r(), Eigen::Vector3d(0, -0.1, 0));
  EXPECT_EQ(rig[1].cam_from_world().t(), Eigen::Vector3d(-0.5, 0, 0));
  EXPECT_NEAR((rig[0].CenterInWorld() - rig[1].CenterInWorld()).norm(), 0.5, 1e-12);
}

// The files written here load in Debian's mrcal (Python) with the same numbers.
TEST(RigIo, MrcalFilesLoadInMrcalPython) {
  TempDir tmp;
  const Rig rig = ExampleRig(kAllModels, 4);
  WriteRig(rig, tmp.File("rig"));
  std::string paths;
  for (const Camera& c : rig.cameras()) paths += " " + tmp.File("rig/" + c.name() + ".cameramodel");
  const std::string script =
      "for p in sys.argv[1:]:\n"
      "    m = mrcal.cameramodel(p)\n"
      "    lens, i = m.intrinsics()\n"
      "    print(lens, *[repr(float(x)) for x in i])\n"
      "    print(*[int(x) for x in m.imagersize()])\n"
      "    print(*[repr(float(x)) for x in m.extrinsics_rt_fromref()])\n";
  std::string out;
  const int status = RunPython(tmp, "mrcal", script, paths, &out);
  if (status == kPythonSkip) GTEST_SKIP() << "/usr/bin/python3 cannot import mrcal";
  ASSERT_EQ(status, 0) << out;
  std::istringstream lines(out);
  for (const Camera& c : rig.cameras()) {
    SCOPED_TRACE(c.name());
    std::string line;
    ASSERT_TRUE(std::getline(lines, line)) << out;
    std::istringstream l1(line);
    std::string lens;
    l1 >> lens;
    EXPECT_EQ(lens, c.lens().Name());
    std::vector<double> in;
    for (double v; l1 >> v;) in.push_back(v);
    ASSERT_EQ(in.size(), c.intrinsics().size());
    for (size_t k = 0; k < in.size(); ++k) EXPECT_EQ(in[k], c.intrinsics()[k]) << k;
    ASSERT_TRUE(std::getline(lines, line));
    EXPECT_EQ(line, std::to_string(c.width()) + " " + std::to_string(c.height()));
    ASSERT_TRUE(std::getline(lines, line));
    std::istringstream l3(line);
    const std::vector<double> rt = c.cam_from_world().ToRt();
    for (size_t k = 0; k < 6; ++k) {
      double v = 0;
      l3 >> v;
      EXPECT_EQ(v, rt[k]) << k;
    }
  }
}

// And a model written by mrcal's Python writer reads here.
TEST(RigIo, ReadsModelWrittenByMrcalPython) {
  TempDir tmp;
  const std::string path = tmp.File("py.cameramodel");
  std::string out;
  const int status = RunPython(
      tmp, "mrcal, numpy as np",
      "mrcal.cameramodel(intrinsics=('LENSMODEL_OPENCV5', np.array([1500.25, 1499.5, 1023.5, "
      "767.5, -0.2, 0.07, 1e-05, -2e-05, 0.003])), imagersize=(2048, 1536), "
      "extrinsics_rt_fromref=np.array([0.1, -0.2, 0.3, 1.5, -0.25, 3.0])).write(sys.argv[1])\n",
      path, &out);
  if (status == kPythonSkip) GTEST_SKIP() << "/usr/bin/python3 cannot import mrcal";
  ASSERT_EQ(status, 0) << out;
  const Rig rig = ReadRig(path);
  ASSERT_EQ(rig.size(), 1u);
  EXPECT_EQ(rig[0].name(), "py");
  EXPECT_EQ(rig[0].lens().Name(), "LENSMODEL_OPENCV5");
  EXPECT_EQ(rig[0].intrinsics(),
            (std::vector<double>{1500.25, 1499.5, 1023.5, 767.5, -0.2, 0.07, 1e-05, -2e-05, 0.003}));
  EXPECT_EQ(rig[0].cam_from_world().r(), Eigen::Vector3d(0.1, -0.2, 0.3));
  EXPECT_EQ(rig[0].cam_from_world().t(), Eigen::Vector3d(1.5, -0.25, 3.0));
}

TEST(RigIo, TomlRoundTrip) {
  TempDir tmp;
  const Rig rig = ExampleRig({"OPENCV4", "OPENCV5", "OPENCV8", "OPENCV12"}, 5);
  WriteRig(rig, tmp.File("calibration.toml"));
  ExpectSameRig(ReadRig(tmp.File("calibration.toml")), rig);
  const std::string text = testing::ReadFile(tmp.File("calibration.toml"));
  EXPECT_THAT(text, HasSubstr("[cam_1]"));
  EXPECT_THAT(text, HasSubstr("fisheye = false"));
  EXPECT_THAT(text, HasSubstr("[metadata]"));
}

TEST(RigIo, TomlPinholeBecomesZeroOpencv4AndOtherModelsAreRefused) {
  TempDir tmp;
  const Rig pinhole = ExampleRig({"PINHOLE"}, 6);
  WriteRig(pinhole, tmp.File("p.toml"));
  const Rig back = ReadRig(tmp.File("p.toml"));
  EXPECT_EQ(back[0].lens().Name(), "LENSMODEL_OPENCV4");
  std::vector<double> expected = pinhole[0].intrinsics();
  expected.insert(expected.end(), 4, 0.0);
  EXPECT_EQ(back[0].intrinsics(), expected);

  const std::string msg = ErrorOf([&] { WriteRig(ExampleRig({"OPENCV4", "CAHVOR"}, 7), tmp.File("c.toml")); });
  EXPECT_THAT(msg, HasSubstr("c.toml: camera 'cam_2' has lens model LENSMODEL_CAHVOR"));
  EXPECT_THAT(msg, HasSubstr("cannot carry"));
  EXPECT_FALSE(fs::exists(tmp.File("c.toml")));
}

TEST(RigIo, TomlCameraTablesKeepRigOrderWithTenOrMoreCameras) {
  TempDir tmp;
  std::vector<std::string> models(12, "OPENCV4");
  const Rig rig = ExampleRig(models, 8);
  WriteRig(rig, tmp.File("big.toml"));
  const std::string text = testing::ReadFile(tmp.File("big.toml"));
  // Zero-padded keys, so that anipose's sorted(keys) keeps the rig order.
  EXPECT_THAT(text, HasSubstr("[cam_01]"));
  EXPECT_THAT(text, HasSubstr("[cam_12]"));
  EXPECT_LT(text.find("[cam_02]"), text.find("[cam_10]"));
  ExpectSameRig(ReadRig(tmp.File("big.toml")), rig);
}

// What Pose2Sim does with the file we write: Python's toml (the parser anipose
// and Pose2Sim use), then cv2.projectPoints with matrix, distortions,
// rotation, translation. It must give our pixels.
TEST(RigIo, TomlReadByPythonTomlProjectsLikeHandbench) {
  TempDir tmp;
  std::vector<Camera> cameras = ExampleRig({"OPENCV4", "OPENCV5", "OPENCV8"}, 9).cameras();
  // Exponent notation, a name that needs quoting.
  cameras.emplace_back("cam \"q\"", 1088, 1920, LensModel::FromName("OPENCV4"),
                       std::vector<double>{1681.25, 1681.0, 543.5, 959.5, 1e-05, -2.5e-07, 9.5e-06, 3e-300},
                       RigidTransform(Eigen::Vector3d(0.1, 2, 0.3), Eigen::Vector3d(0, 0, 3)));
  const Rig rig(cameras);
  WriteRig(rig, tmp.File("calibration.toml"));
  EXPECT_THAT(testing::ReadFile(tmp.File("calibration.toml")), HasSubstr("9.5e-06"));
  const Eigen::Vector3d p(0.1, -0.2, 0.3);
  const std::string script =
      "calib = toml.load(sys.argv[1])\n"
      "for key in calib:\n"
      "    if key == 'metadata': continue\n"
      "    c = calib[key]\n"
      "    q, _ = cv2.projectPoints(np.array([[0.1, -0.2, 0.3]]), np.array(c['rotation']),\n"
      "                             np.array(c['translation']), np.array(c['matrix']),\n"
      "                             np.array(c['distortions']))\n"
      "    print(c['name'].replace(' ', '_'), c['size'][0], c['size'][1], repr(q[0, 0, 0]), repr(q[0, 0, 1]))\n"
      "print('metadata', calib['metadata']['adjusted'])\n";
  std::string out;
  const int status = RunPython(tmp, "toml, cv2, numpy as np", script, tmp.File("calibration.toml"), &out);
  if (status == kPythonSkip) GTEST_SKIP() << "/usr/bin/python3 lacks toml, cv2 or numpy";
  ASSERT_EQ(status, 0) << out;
  std::istringstream lines(out);
  for (const Camera& c : rig.cameras()) {
    std::string name;
    int w = 0, h = 0;
    double u = 0, v = 0;
    lines >> name >> w >> h >> u >> v;
    std::string expected_name = c.name();
    std::replace(expected_name.begin(), expected_name.end(), ' ', '_');
    EXPECT_EQ(name, expected_name);
    EXPECT_EQ(w, c.width());
    EXPECT_EQ(h, c.height());
    const Eigen::Vector2d q = c.Project(p);
    // OpenCV and mrcal evaluate the same model: rounding only.
    EXPECT_NEAR(u, q[0], 1e-9) << c.name();
    EXPECT_NEAR(v, q[1], 1e-9) << c.name();
  }
  std::string tail;
  std::getline(lines >> std::ws, tail);
  EXPECT_EQ(tail, "metadata False");
}

TEST(RigIo, TomlAniposeFixture) {
  const Rig rig = ReadRig(Fixture("anipose.toml"));
  // File order ([cam_2] then [cam_10]), names from `name`.
  ASSERT_EQ(rig.Names(), (std::vector<std::string>{"B", "A"}));
  // k1 only -> OPENCV4 with zeros; 5 coefficients -> OPENCV5.
  EXPECT_EQ(rig[0].lens().Name(), "LENSMODEL_OPENCV4");
  EXPECT_EQ(rig[0].intrinsics(), (std::vector<double>{1510.5, 1510.5, 640, 512, -0.12, 0, 0, 0}));
  EXPECT_EQ(rig[1].lens().Name(), "LENSMODEL_OPENCV5");
  EXPECT_EQ(rig[1].intrinsics()[4], -0.1);
  EXPECT_EQ(rig[0].width(), 1280);
  EXPECT_EQ(rig[0].height(), 1024);
  EXPECT_EQ(rig[0].cam_from_world().r(), Eigen::Vector3d(0.01, -0.6, 0.02));
  EXPECT_EQ(rig[1].cam_from_world().t(), Eigen::Vector3d(-0.4, 0, 2));
}

TEST(RigIo, Pose2SimDemoCalibration) {
  const std::string path = Pose2SimToml();
  if (path.empty()) GTEST_SKIP() << "no ../shared/data/pose2sim_demo";
  const Rig rig = ReadRig(path);
  ASSERT_EQ(rig.Names(), (std::vector<std::string>{"cam_01", "cam_02", "cam_03", "cam_04"}));
  for (const Camera& c : rig.cameras()) {
    SCOPED_TRACE(c.name());
    // Portrait video: size = [width, height].
    EXPECT_EQ(c.width(), 1088);
    EXPECT_EQ(c.height(), 1920);
    EXPECT_EQ(c.lens().Name(), "LENSMODEL_OPENCV4");
    EXPECT_NEAR(c.intrinsics()[0], 1675, 10);
    // Qualisys world, Z up: cameras 3-4.5 m from the origin at 1.7-2.1 m
    // height, tilted down, aiming within 20 degrees of the origin.
    const Eigen::Vector3d centre = c.CenterInWorld();
    EXPECT_GT(centre.norm(), 3.0);
    EXPECT_LT(centre.norm(), 4.5);
    EXPECT_GT(centre.z(), 1.6);
    EXPECT_LT(centre.z(), 2.2);
    const Eigen::Vector3d forward = c.cam_from_world().R().row(2).transpose();
    EXPECT_LT(forward.z(), -0.3);
    EXPECT_GT(forward.dot(-centre.normalized()), std::cos(20 * M_PI / 180));
    // A point 3 m in front projects onto the principal point.
    const Eigen::Vector2d pp = c.Project(centre + 3 * forward);
    EXPECT_NEAR(pp[0], c.intrinsics()[2], 1e-6);
    EXPECT_NEAR(pp[1], c.intrinsics()[3], 1e-6);
    // The origin (where the subject stands) is in view, and 1 m above it is
    // higher in the image (world Z up, image v down).
    const Eigen::Vector2d origin = c.Project({0, 0, 0});
    const Eigen::Vector2d above = c.Project({0, 0, 1});
    EXPECT_TRUE(c.InImage(origin));
    EXPECT_TRUE(c.InImage(above));
    EXPECT_LT(above[1], origin[1]);
    // Same pixels as OpenCV with the file's numbers.
    const std::vector<double>& in = c.intrinsics();
    const cv::Mat K = (cv::Mat_<double>(3, 3) << in[0], 0, in[2], 0, in[1], in[3], 0, 0, 1);
    const Eigen::Vector3d& r = c.cam_from_world().r();
    const Eigen::Vector3d& t = c.cam_from_world().t();
    std::vector<cv::Point2d> q;
    cv::projectPoints(std::vector<cv::Point3d>{{0, 0, 0}}, cv::Vec3d(r[0], r[1], r[2]),
                      cv::Vec3d(t[0], t[1], t[2]), K,
                      cv::Mat(std::vector<double>(in.begin() + 4, in.end()), true), q);
    EXPECT_NEAR(q[0].x, origin[0], 1e-9);
    EXPECT_NEAR(q[0].y, origin[1], 1e-9);
  }
  const std::string table = DescribeRig(rig);
  EXPECT_THAT(table, HasSubstr("1088x1920"));
  EXPECT_THAT(table, HasSubstr("OPENCV4"));
}

TEST(RigIo, OpenCvYamlRoundTripAllModels) {
  TempDir tmp;
  const Rig rig = ExampleRig(kAllModels, 10);
  WriteRig(rig, tmp.File("rig.yml"));
  const std::string text = testing::ReadFile(tmp.File("rig.yml"));
  EXPECT_EQ(text.rfind("%YAML:1.0", 0), 0u);
  EXPECT_THAT(text, HasSubstr("camera_matrix: !!opencv-matrix"));
  ExpectSameRig(ReadRig(tmp.File("rig.yml")), rig);
  // OpenCV users read the matrices directly.
  cv::FileStorage fs(tmp.File("rig.yml"), cv::FileStorage::READ);
  cv::Mat K, dist, rvec;
  fs["cameras"][3]["camera_matrix"] >> K;
  fs["cameras"][3]["distortion_coefficients"] >> dist;
  fs["cameras"][3]["rvec"] >> rvec;
  EXPECT_EQ(K.at<double>(0, 0), rig[3].intrinsics()[0]);
  EXPECT_EQ(K.at<double>(1, 2), rig[3].intrinsics()[3]);
  EXPECT_EQ(static_cast<int>(dist.total()), 8);
  EXPECT_EQ(rvec.at<double>(2), rig[3].cam_from_world().r()[2]);
}

TEST(RigIo, OpenCvYamlCameraMatrixOnly) {
  const Rig rig = ReadRig(Fixture("opencv_only.yml"));
  ASSERT_EQ(rig.Names(), (std::vector<std::string>{"left", "right"}));
  EXPECT_EQ(rig[0].lens().Name(), "LENSMODEL_OPENCV5");
  EXPECT_EQ(rig[0].intrinsics(),
            (std::vector<double>{500, 505, 319.5, 239.5, -0.1, 0.01, 0.001, -0.002, 0.0005}));
  EXPECT_EQ(rig[1].lens().Name(), "LENSMODEL_PINHOLE");
  EXPECT_EQ(rig[1].cam_from_world().r(), Eigen::Vector3d(0, -0.2, 0));
  EXPECT_EQ(rig[1].cam_from_world().t(), Eigen::Vector3d(-0.3, 0, 0.02));
}

TEST(RigIo, ConversionsBetweenFormats) {
  TempDir tmp;
  const std::string pose2sim = Pose2SimToml();
  const Rig original = pose2sim.empty() ? ReadRig(Fixture("anipose.toml")) : ReadRig(pose2sim);
  // toml -> mrcal directory -> OpenCV YAML -> toml, and each back.
  WriteRig(original, tmp.File("rig_dir"));
  const Rig from_mrcal = ReadRig(tmp.File("rig_dir"));
  WriteRig(from_mrcal, tmp.File("rig.yaml"));
  const Rig from_yaml = ReadRig(tmp.File("rig.yaml"));
  WriteRig(from_yaml, tmp.File("again.toml"));
  const Rig from_toml = ReadRig(tmp.File("again.toml"));
  if (pose2sim.empty()) {
    // The fixture's names (B, A) are not in file-name order: a directory
    // reads back sorted.
    EXPECT_EQ(from_mrcal.Names(), (std::vector<std::string>{"A", "B"}));
    ExpectSameRig(from_toml, from_mrcal);
  } else {
    ExpectSameRig(from_mrcal, original);
    ExpectSameRig(from_yaml, original);
    ExpectSameRig(from_toml, original);
  }
  // Named formats regardless of extension.
  WriteRig(original, tmp.File("rig.txt"), RigFormat::kOpenCvYaml);
  ExpectSameRig(ReadRig(tmp.File("rig.txt"), RigFormat::kOpenCvYaml), original);
  WriteRig(original, tmp.File("cal.txt"), RigFormat::kToml);
  ExpectSameRig(ReadRig(tmp.File("cal.txt"), RigFormat::kToml), original);
}

// ---------------------------------------------------------------------------
// Bad input: each a clear hb::Error naming the file and the field
// ---------------------------------------------------------------------------

struct BadCase {
  std::string file;      // written into a temp dir
  std::string content;
  std::vector<std::string> expected;  // substrings of the message
};

void ExpectBadCases(const std::vector<BadCase>& cases) {
  TempDir tmp;
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.file);
    const std::string path = tmp.File(c.file);
    testing::WriteFile(path, c.content);
    const std::string msg = ErrorOf([&] { ReadRig(path); });
    ASSERT_FALSE(msg.empty()) << "no error for " << c.file;
    EXPECT_THAT(msg, HasSubstr(path));
    for (const std::string& e : c.expected) EXPECT_THAT(msg, HasSubstr(e));
  }
}

const char* kTomlCam =
    "[cam_1]\n"
    "name = \"left\"\n"
    "size = [ 640, 480]\n"
    "matrix = [ [ 500.0, 0.0, 319.5], [ 0.0, 500.0, 239.5], [ 0.0, 0.0, 1.0]]\n"
    "distortions = [ -0.1, 0.01, 0.0, 0.0]\n"
    "rotation = [ 0.0, 0.0, 0.0]\n"
    "translation = [ 0.0, 0.0, 0.0]\n";

std::string TomlWith(const std::string& key, const std::string& line) {
  std::istringstream in(kTomlCam);
  std::string out, l;
  while (std::getline(in, l)) {
    if (l.rfind(key + " =", 0) == 0) {
      if (!line.empty()) out += line + "\n";
    } else {
      out += l + "\n";
    }
  }
  return out;
}

TEST(RigIoBadInput, Toml) {
  ExpectBadCases({
      {"partial.toml", std::string(kTomlCam) + "[cam_2]\nbad = 1\n", {"[cam_2].size: missing"}},
      {"truncated.toml", testing::ReadFile(Fixture("truncated.toml")), {":4:", "TOML syntax error"}},
      {"malformed.toml", testing::ReadFile(Fixture("malformed.toml")), {":4:", "TOML syntax error"}},
      {"dist.toml", TomlWith("distortions", "distortions = [ 0.1, 0.2, 0.3]"),
       {"[cam_1].distortions: expected 0 or 1 or 4 or 5 or 8 or 12 numbers", "got 3"}},
      {"nan.toml", TomlWith("translation", "translation = [ 0.0, nan, 1.0]"),
       {"[cam_1].translation[1] = nan is not finite"}},
      {"inf.toml", TomlWith("matrix", "matrix = [ [ inf, 0.0, 319.5], [ 0.0, 500.0, 239.5], [ 0.0, 0.0, 1.0]]"),
       {"[cam_1].matrix[0][0] = inf is not finite"}},
      {"zero.toml", TomlWith("size", "size = [ 0, 480]"),
       {"[cam_1].size = [0, 480]", "positive whole numbers"}},
      {"missing.toml", TomlWith("rotation", ""), {"[cam_1].rotation: missing", "Rodrigues"}},
      {"type.toml", TomlWith("matrix", "matrix = \"K\""), {"[cam_1].matrix", "got a string"}},
      {"type2.toml", TomlWith("size", "size = [ \"640\", 480]"),
       {"[cam_1].size[0]: expected a number, got a string"}},
      {"skew.toml", TomlWith("matrix", "matrix = [ [ 500.0, 1.0, 319.5], [ 0.0, 500.0, 239.5], [ 0.0, 0.0, 1.0]]"),
       {"[cam_1].matrix[0][1] (skew) = 1"}},
      {"fisheye.toml", std::string(kTomlCam) + "fisheye = true\n",
       {"[cam_1].fisheye = true", "mrcal 2.2 has no such lens model"}},
      {"focal.toml", TomlWith("matrix", "matrix = [ [ -500.0, 0.0, 319.5], [ 0.0, 500.0, 239.5], [ 0.0, 0.0, 1.0]]"),
       {"[cam_1]: camera 'left'", "focal lengths"}},
      {"empty.toml", "[metadata]\nadjusted = false\n", {"no cameras"}},
      {"dup.toml", std::string(kTomlCam) + "\n" + TomlWith("name", "name = \"left\"").replace(0, 7, "[cam_2]"),
       {"camera name 'left' appears twice"}},
      {"top.toml", std::string("version = 2\n") + kTomlCam, {"top-level key 'version' is a integer"}},
  });
}

TEST(RigIoBadInput, Cameramodel) {
  const std::string good =
      "{ 'lensmodel': 'LENSMODEL_OPENCV4', 'intrinsics': [500, 500, 319.5, 239.5, 0, 0, 0, 0],\n"
      "  'imagersize': [640, 480],\n  'extrinsics': [0, 0, 0, 0, 0, 0] }\n";
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  ExpectBadCases({
      {"truncated.cameramodel", testing::ReadFile(Fixture("truncated.cameramodel")),
       {":3:", "truncated .cameramodel: '[' is never closed"}},
      {"malformed.cameramodel", testing::ReadFile(Fixture("malformed.cameramodel")),
       {"mrcal cannot parse this .cameramodel"}},
      {"garbage.cameramodel", "lensmodel = OPENCV4\n", {"expected a Python dict starting with '{'"}},
      {"bracket.cameramodel", with("[640, 480]", "[640, 480)"), {":2:", "unexpected ')'"}},
      {"empty.cameramodel", "\n", {"empty file"}},
      {"lens.cameramodel", with("OPENCV4", "OPENCV9"),
       {":1: lensmodel", "Unknown lens model 'OPENCV9'. Did you mean 'OPENCV", "CAHVOR"}},
      {"count.cameramodel", with(", 0, 0, 0, 0]", ", 0, 0, 0]"),
       {"intrinsics: expected 8 numbers", "got 7"}},
      {"nan.cameramodel", with("319.5", "nan"), {"intrinsics[2] = nan is not finite"}},
      {"inf.cameramodel", with("[0, 0, 0, 0, 0, 0]", "[0, 0, 0, 0, 0, 1e999]"),
       {"extrinsics[5] = 1e999 is not finite"}},
      {"zero.cameramodel", with("[640, 480]", "[0, 480]"), {":2:", "imagersize = [0, 480]"}},
      {"missing.cameramodel", with("'extrinsics'", "'extrinsic'"), {"missing key 'extrinsics'"}},
      {"type.cameramodel", with("[640, 480]", "'640x480'"), {"imagersize: expected a list of numbers"}},
      {"type2.cameramodel", with("'LENSMODEL_OPENCV4'", "4"), {"lensmodel: expected a quoted lens model name"}},
      {"word.cameramodel", with("319.5", "cx"), {"intrinsics[2] = 'cx' is not a number"}},
      {"focal.cameramodel", with("[500, 500", "[500, -500"), {"camera 'focal'", "focal lengths"}},
  });
}

TEST(RigIoBadInput, OpenCvYaml) {
  const std::string good =
      "%YAML:1.0\n---\ncameras:\n"
      "   - name: left\n"
      "     image_width: 640\n"
      "     image_height: 480\n"
      "     lens_model: LENSMODEL_OPENCV4\n"
      "     intrinsics: [ 500., 500., 319.5, 239.5, 0., 0., 0., 0. ]\n"
      "     rvec: [ 0., 0., 0. ]\n"
      "     tvec: [ 0., 0., 0. ]\n";
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  const std::string second = good.substr(good.find("   - name"));
  ExpectBadCases({
      {"truncated.yml", testing::ReadFile(Fixture("truncated.yml")), {"malformed or truncated YAML"}},
      {"malformed.yml", testing::ReadFile(Fixture("malformed.yml")),
       {"malformed or truncated YAML", "Missing , between the elements"}},
      {"noheader.yml", good.substr(10), {"must start with \"%YAML:1.0\""}},
      // A flow sequence left open at the end: OpenCV 4.6's parser never
      // returns on it (found by the rig_opencv fuzzer).
      {"open.yml", good.substr(0, good.find("319.5")) + "31",
       {"malformed or truncated YAML", "'[' or '{' flow collection is not closed"}},
      {"lens.yml", with("OPENCV4", "OPENCV44"),
       {"cameras[0].lens_model", "Unknown lens model 'OPENCV44'. Did you mean 'OPENCV4'?"}},
      {"count.yml", with(" 0., 0. ]", " 0. ]"), {"cameras[0]", "needs 8 intrinsics, got 7"}},
      {"nan.yml", with("319.5", ".nan"), {"cameras[0].intrinsics[2] = ", "nan is not finite"}},
      {"inf.yml", with("[ 0., 0., 0. ]\n     tvec", "[ 0., -.inf, 0. ]\n     tvec"),
       {"cameras[0].rvec[1] = -inf is not finite"}},
      {"zero.yml", with("image_width: 640", "image_width: 0"),
       {"cameras[0].image_width = 0: expected pixels, a whole number in [1, 1000000]"}},
      {"missing.yml", with("     tvec: [ 0., 0., 0. ]\n", ""), {"cameras[0].tvec: missing"}},
      {"nocams.yml", "%YAML:1.0\n---\nrig: 1\n", {"missing key 'cameras'"}},
      {"type.yml", with("image_width: 640", "image_width: \"640\""),
       {"cameras[0].image_width: expected an integer", "got a string"}},
      {"type2.yml", with("intrinsics: [", "intrinsics: 5 #"),
       {"cameras[0].intrinsics: expected a sequence of numbers or an !!opencv-matrix"}},
      {"empty.yml", "%YAML:1.0\n---\ncameras: []\n", {"empty rig"}},
      {"dup.yml", good + second, {"camera name 'left' appears twice"}},
      {"disagree.yml",
       with("     rvec", "     camera_matrix: !!opencv-matrix\n        rows: 3\n        cols: 3\n"
                           "        dt: d\n        data: [ 500., 0., 320., 0., 500., 239.5, 0., 0., 1. ]\n     rvec"),
       {"cameras[0].camera_matrix disagrees with", "intrinsics"}},
  });
}

TEST(RigIoBadInput, MissingFilesEmptyRigsAndWriteErrors) {
  TempDir tmp;
  EXPECT_THAT(ErrorOf([&] { ReadRig(tmp.File("none.toml")); }), HasSubstr("none.toml: no such file"));
  EXPECT_THAT(ErrorOf([&] { ReadRig(tmp.File("none.yml")); }), HasSubstr("none.yml: no such file"));
  EXPECT_THAT(ErrorOf([&] { ReadRig(tmp.File("none.cameramodel")); }),
              HasSubstr("none.cameramodel: no such file"));
  EXPECT_THAT(ErrorOf([&] { ReadRig(tmp.File("none_dir")); }),
              HasSubstr("none_dir: no such file or directory"));
  fs::create_directories(tmp.File("empty_dir"));
  EXPECT_THAT(ErrorOf([&] { ReadRig(tmp.File("empty_dir")); }),
              HasSubstr("empty_dir: empty rig: the directory holds no .cameramodel files"));
  EXPECT_THAT(ErrorOf([&] { ReadRig(tmp.File("empty_dir"), RigFormat::kToml); }),
              HasSubstr("is a directory, expected a file"));
  for (const char* out : {"e.toml", "e.yml", "e_dir", "e.cameramodel"})
    EXPECT_THAT(ErrorOf([&] { WriteRig(Rig(), tmp.File(out)); }), HasSubstr("cannot write an empty rig"));
  EXPECT_THAT(ErrorOf([&] { WriteRig(ExampleRig({"PINHOLE"}, 1), tmp.File("no/such/dir/r.yml")); }),
              HasSubstr("does not exist"));
  const Rig slash({Camera("a/b", 640, 480, LensModel(), {500, 500, 319.5, 239.5}, RigidTransform())});
  EXPECT_THAT(ErrorOf([&] { WriteRig(slash, tmp.File("slash_dir")); }),
              HasSubstr("camera name 'a/b' cannot be a file name"));
}

// Every prefix of a valid file (a file cut off anywhere) either reads or gives
// an hb::Error naming the file: never a crash or another exception.
TEST(RigIoBadInput, EveryTruncationIsAnErrorOrAValidRig) {
  TempDir tmp;
  const Rig rig = ExampleRig({"OPENCV4", "PINHOLE"}, 12);
  const Rig one = ExampleRig({"OPENCV8"}, 13);
  WriteRig(rig, tmp.File("full.toml"));
  WriteRig(rig, tmp.File("full.yml"));
  WriteRig(one, tmp.File("full.cameramodel"));
  for (const std::string ext : {".toml", ".yml", ".cameramodel"}) {
    SCOPED_TRACE(ext);
    const std::string text = testing::ReadFile(tmp.File("full" + ext));
    const std::string path = tmp.File("cut" + ext);
    int errors = 0, cuts = 0;
    // Every byte of the head, then every 7th (file writes are the cost here).
    for (size_t n = 0; n < text.size(); n += n < 64 ? 1 : 7) {
      ++cuts;
      testing::WriteFile(path, text.substr(0, n));
      try {
        const Rig r = ReadRig(path);
        EXPECT_FALSE(r.empty());
      } catch (const Error& e) {
        ++errors;
        EXPECT_THAT(e.what(), HasSubstr(path)) << n;
      } catch (const std::exception& e) {
        ADD_FAILURE() << "cut at " << n << ": " << e.what();
      }
    }
    // Most prefixes miss something.
    EXPECT_GT(errors, cuts * 9 / 10);
  }
}

// ---------------------------------------------------------------------------
// DescribeRig
// ---------------------------------------------------------------------------

TEST(DescribeRig, ListsCamerasAndBaselines) {
  const Rig rig = ReadRig(Fixture("mrcal_dir"));
  const std::string table = DescribeRig(rig);
  EXPECT_THAT(table, HasSubstr("left"));
  EXPECT_THAT(table, HasSubstr("OPENCV8"));
  EXPECT_THAT(table, HasSubstr("PINHOLE"));
  EXPECT_THAT(table, HasSubstr("2048x1536"));
  EXPECT_THAT(table, HasSubstr("1800.50"));
  EXPECT_THAT(table, HasSubstr("1801.25"));
  // left at the origin looking along +z.
  EXPECT_THAT(table, HasSubstr("(  0.000,   0.000,   0.000)"));
  EXPECT_THAT(table, HasSubstr("( 0.000,  0.000,  1.000)"));
  EXPECT_THAT(table, HasSubstr("baselines (m)"));
  EXPECT_THAT(table, HasSubstr("0.500"));
}

// ---------------------------------------------------------------------------
// Units
// ---------------------------------------------------------------------------

namespace units_test {

// A toml camera table with translation `t` (in whatever unit) and a fixed
// matrix.
std::string TomlCamera(const std::string& key, const std::string& t) {
  return "[" + key + "]\nname = \"" + key +
         "\"\nsize = [ 1280, 1024 ]\n"
         "matrix = [ [ 1402.5, 0.0, 640.0 ], [ 0.0, 1402.5, 512.0 ], [ 0.0, 0.0, 1.0 ] ]\n"
         "distortions = [ -0.08, 0.0, 0.0, 0.0 ]\nrotation = [ 0.0, 0.3, 0.0 ]\n"
         "translation = " +
         t + "\n\n";
}

}  // namespace units_test

TEST(RigUnits, TomlMetadataUnitsScaleTranslationsNotIntrinsics) {
  TempDir tmp;
  const std::string cams = units_test::TomlCamera("a", "[ 250.0, -40.0, 1900.0 ]") +
                           units_test::TomlCamera("b", "[ -300.0, 0.0, 2100.0 ]");
  testing::WriteFile(tmp.File("mm.toml"), cams + "[metadata]\nunits = \"mm\"\n");
  testing::WriteFile(tmp.File("cm.toml"), cams + "[metadata]\nunits = \"cm\"\n");
  testing::WriteFile(tmp.File("none.toml"), cams);
  const Rig as_written = ReadRig(tmp.File("none.toml"));
  const Rig mm = ReadRig(tmp.File("mm.toml"));
  const Rig cm = ReadRig(tmp.File("cm.toml"));
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(mm[i].cam_from_world().t(), 0.001 * as_written[i].cam_from_world().t());
    EXPECT_EQ(cm[i].cam_from_world().t(), 0.01 * as_written[i].cam_from_world().t());
    EXPECT_EQ(mm[i].cam_from_world().r(), as_written[i].cam_from_world().r());
    // Intrinsics are pixels: unchanged.
    EXPECT_EQ(mm[i].intrinsics(), as_written[i].intrinsics());
    EXPECT_EQ(cm[i].intrinsics(), as_written[i].intrinsics());
  }
  EXPECT_NEAR(mm[0].cam_from_world().t().z(), 1.9, 1e-15);
  // The camera centre scales with the translation.
  EXPECT_NEAR((mm[0].CenterInWorld() - 0.001 * as_written[0].CenterInWorld()).norm(), 0, 1e-15);
  // Units given by the caller: for a file without units, or agreeing with it.
  ExpectSameRig(ReadRig(tmp.File("none.toml"), RigFormat::kAuto, "mm"), mm);
  ExpectSameRig(ReadRig(tmp.File("mm.toml"), RigFormat::kAuto, "mm"), mm);
  ExpectSameRig(ReadRig(tmp.File("none.toml"), RigFormat::kAuto, "m"), as_written);
  // An explicit conflict is an error naming the file and both units.
  const std::string conflict =
      ErrorOf([&] { ReadRig(tmp.File("mm.toml"), RigFormat::kAuto, "m"); });
  EXPECT_THAT(conflict,
              HasSubstr("mm.toml: [metadata].units = mm but the rig was read with units m"));
  EXPECT_THAT(ErrorOf([&] { ReadRig(tmp.File("mm.toml"), RigFormat::kAuto, "km"); }),
              HasSubstr("Unknown rig units 'km'"));
  // Written back in metres, without a units key.
  WriteRig(mm, tmp.File("metres.toml"));
  EXPECT_THAT(testing::ReadFile(tmp.File("metres.toml")), ::testing::Not(HasSubstr("units")));
  ExpectSameRig(ReadRig(tmp.File("metres.toml")), mm);
}

TEST(RigUnits, BadTomlUnitsAreErrors) {
  TempDir tmp;
  const std::string cams = units_test::TomlCamera("a", "[ 0.0, 0.0, 2.0 ]");
  testing::WriteFile(tmp.File("km.toml"), cams + "[metadata]\nunits = \"km\"\n");
  EXPECT_THAT(ErrorOf([&] { ReadRig(tmp.File("km.toml")); }),
              AllOf(HasSubstr("km.toml:10: [metadata].units = \"km\""),
                    HasSubstr("expected \"m\", \"cm\" or \"mm\"")));
  testing::WriteFile(tmp.File("num.toml"), cams + "[metadata]\nunits = 1000\n");
  EXPECT_THAT(ErrorOf([&] { ReadRig(tmp.File("num.toml")); }),
              HasSubstr("[metadata].units = a integer"));
  testing::WriteFile(tmp.File("top.toml"), "units = \"mm\"\n" + cams);
  EXPECT_THAT(ErrorOf([&] { ReadRig(tmp.File("top.toml")); }),
              AllOf(HasSubstr("top.toml:1: top-level key 'units'"), HasSubstr("[metadata]")));
}

TEST(RigUnits, OpenCvYamlAndMrcal) {
  TempDir tmp;
  const Rig rig = ExampleRig({"OPENCV4", "PINHOLE"}, 21);
  WriteRig(rig, tmp.File("rig.yml"));
  std::string text = testing::ReadFile(tmp.File("rig.yml"));
  const size_t at = text.find("cameras:");
  ASSERT_NE(at, std::string::npos);
  testing::WriteFile(tmp.File("cm.yml"), std::string(text).insert(at, "units: cm\n"));
  testing::WriteFile(tmp.File("bad.yml"), std::string(text).insert(at, "units: inch\n"));
  const Rig cm = ReadRig(tmp.File("cm.yml"));
  for (size_t i = 0; i < rig.size(); ++i) {
    EXPECT_EQ(cm[i].cam_from_world().t(), 0.01 * rig[i].cam_from_world().t());
    EXPECT_EQ(cm[i].intrinsics(), rig[i].intrinsics());
  }
  EXPECT_THAT(ErrorOf([&] { ReadRig(tmp.File("cm.yml"), RigFormat::kAuto, "mm"); }),
              HasSubstr("cm.yml: units = cm but the rig was read with units mm"));
  EXPECT_THAT(ErrorOf([&] { ReadRig(tmp.File("bad.yml")); }),
              HasSubstr("bad.yml: units: 'inch': expected m, cm or mm"));
  // mrcal files have no units key: the caller's units apply.
  WriteRig(rig, tmp.File("dir"));
  const Rig mm = ReadRig(tmp.File("dir"), RigFormat::kAuto, "mm");
  EXPECT_EQ(mm[0].cam_from_world().t(), 0.001 * rig[0].cam_from_world().t());
  EXPECT_EQ(mm[1].intrinsics(), rig[1].intrinsics());
}

// ---------------------------------------------------------------------------
// Plausibility
// ---------------------------------------------------------------------------

namespace plausibility_test {

// A pinhole camera at `centre` looking at `target` (world z up).
Camera LookingAt(const std::string& name, const Eigen::Vector3d& centre,
                 const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - centre).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R << x.transpose(), y.transpose(), z.transpose();
  return Camera(name, 2048, 1536, LensModel::FromName("PINHOLE"), {1700, 1700, 1023.5, 767.5},
                RigidTransform::FromRotationMatrix(R, -R * centre));
}

// Four cameras 2 m around a target 1 m above the origin.
std::vector<Camera> Ring() {
  std::vector<Camera> cams;
  for (int i = 0; i < 4; ++i) {
    const double a = i * M_PI / 2;
    cams.push_back(
        LookingAt("c" + std::to_string(i + 1), {2 * std::cos(a), 2 * std::sin(a), 1.8}, {0, 0, 1}));
  }
  return cams;
}

std::vector<std::string> Checks(const std::vector<RigFinding>& findings,
                                RigFindingSeverity severity) {
  std::vector<std::string> out;
  for (const RigFinding& f : findings)
    if (f.severity == severity) out.push_back(f.check);
  return out;
}

}  // namespace plausibility_test

using plausibility_test::Checks;
using plausibility_test::LookingAt;
using plausibility_test::Ring;

TEST(RigPlausibility, ShippedAndTestRigsPass) {
  std::vector<std::string> paths = {
      Fixture("anipose.toml"), Fixture("mrcal_dir"), Fixture("opencv_only.yml"),
      testing::SourcePath("tests/data/recordings/trial1/calibration.toml")};
  if (!Pose2SimToml().empty()) paths.push_back(Pose2SimToml());
  for (const std::string& path : paths) {
    SCOPED_TRACE(path);
    const std::vector<RigFinding> findings = CheckRigPlausible(ReadRig(path), path);
    for (const RigFinding& f : findings) ADD_FAILURE() << f.message;
  }
  EXPECT_TRUE(CheckRigPlausible(Rig(Ring()), "ring").empty());
  // One camera: nothing to compare.
  EXPECT_TRUE(CheckRigPlausible(Rig({Ring()[0]}), "one").empty());
}

TEST(RigPlausibility, MillimetreRigReadAsMetresIsAnErrorWithAdvice) {
  const std::string path = Fixture("anipose_mm.toml");
  const std::vector<RigFinding> findings = CheckRigPlausible(ReadRig(path), path);
  ASSERT_FALSE(findings.empty());
  const RigFinding& f = findings[0];
  EXPECT_EQ(f.check, "units");
  EXPECT_EQ(f.severity, RigFindingSeverity::kError);
  EXPECT_THAT(f.message, HasSubstr(path + ": camera 'cam_B' is 25"));
  EXPECT_THAT(f.message, HasSubstr("m from the centroid of the 4 camera centres"));
  EXPECT_THAT(f.message, HasSubstr("more than 50 m"));
  EXPECT_THAT(f.message, HasSubstr("units: mm"));
  EXPECT_THAT(f.message, HasSubstr("data.rig_units: mm"));
  // In millimetres the spread is fine; the copied camera is still an error.
  const std::vector<RigFinding> in_mm =
      CheckRigPlausible(ReadRig(path, RigFormat::kAuto, "mm"), path);
  EXPECT_EQ(Checks(in_mm, RigFindingSeverity::kError), std::vector<std::string>{"same_pose"});
  EXPECT_TRUE(Checks(in_mm, RigFindingSeverity::kWarning).empty());
  // A ring 1000 times too large, likewise; just under 50 m from the centroid passes.
  std::vector<Camera> big;
  for (const Camera& c : Ring())
    big.emplace_back(c.name(), c.width(), c.height(), c.lens(), c.intrinsics(),
                     RigidTransform(c.cam_from_world().r(), 1000 * c.cam_from_world().t()));
  EXPECT_EQ(Checks(CheckRigPlausible(Rig(big), "big"), RigFindingSeverity::kError),
            std::vector<std::string>{"units"});
  std::vector<Camera> wide;
  for (const Camera& c : Ring())
    wide.emplace_back(c.name(), c.width(), c.height(), c.lens(), c.intrinsics(),
                      RigidTransform(c.cam_from_world().r(), 23 * c.cam_from_world().t()));
  EXPECT_TRUE(CheckRigPlausible(Rig(wide), "wide").empty());
}

TEST(RigPlausibility, IdenticalPosesAreAnErrorNamingBothCameras) {
  const std::string path = Fixture("anipose_mm.toml");
  const Rig rig = ReadRig(path, RigFormat::kAuto, "mm");
  const std::vector<RigFinding> findings = CheckRigPlausible(rig, path);
  ASSERT_EQ(findings.size(), 1u);
  EXPECT_EQ(findings[0].check, "same_pose");
  EXPECT_THAT(findings[0].message,
              AllOf(HasSubstr(path + ": cameras 'cam_C' and 'cam_D' have the same pose"),
                    HasSubstr("centres 0.0000 m apart, orientations 0.000 deg apart"),
                    HasSubstr("the same lens model, image size and intrinsics")));
  EXPECT_THAT(ErrorOf([&] { RequirePlausibleRig(rig, path); }), HasSubstr("'cam_C' and 'cam_D'"));
  // Same centre, different orientation: a warning (zero baseline).
  std::vector<Camera> cams = Ring();
  cams.push_back(LookingAt("c5", cams[0].CenterInWorld(), {0, 0, 0.5}));
  const std::vector<RigFinding> shared = CheckRigPlausible(Rig(cams), "shared");
  ASSERT_EQ(shared.size(), 1u);
  EXPECT_EQ(shared[0].severity, RigFindingSeverity::kWarning);
  EXPECT_THAT(shared[0].message, HasSubstr("cameras 'c1' and 'c5' share a centre"));
  EXPECT_EQ(RequirePlausibleRig(Rig(cams), "shared").size(), 1u);
}

TEST(RigPlausibility, CommonRegion) {
  // One camera turned away: a warning naming it.
  std::vector<Camera> cams = Ring();
  cams[2] = LookingAt("c3", cams[2].CenterInWorld(), 2 * cams[2].CenterInWorld());
  std::vector<RigFinding> findings = CheckRigPlausible(Rig(cams), "away.toml");
  ASSERT_EQ(findings.size(), 1u);
  EXPECT_EQ(findings[0].check, "common_region");
  EXPECT_EQ(findings[0].severity, RigFindingSeverity::kWarning);
  EXPECT_THAT(findings[0].message,
              AllOf(HasSubstr("away.toml: camera 'c3' does not look at the region"),
                    HasSubstr("seen by 3 of the 4 cameras"), HasSubstr("is behind it")));
  // Looking sideways: outside its view.
  cams = Ring();
  cams[1] =
      LookingAt("c2", cams[1].CenterInWorld(), cams[1].CenterInWorld() + Eigen::Vector3d(1, 0, 0));
  findings = CheckRigPlausible(Rig(cams), "side");
  ASSERT_EQ(findings.size(), 1u);
  EXPECT_THAT(findings[0].message, AllOf(HasSubstr("'c2'"), HasSubstr("is outside its view")));
  // Outward-facing cameras 90 deg apart still share a view far away (the
  // lenient view is 100 deg wide); 120 deg apart they do not: no two look at
  // a common region.
  cams = Ring();
  for (Camera& c : cams) c = LookingAt(c.name(), c.CenterInWorld(), 2 * c.CenterInWorld());
  findings = CheckRigPlausible(Rig(cams), "out4.toml");
  for (const RigFinding& f : findings) EXPECT_EQ(f.severity, RigFindingSeverity::kWarning) << f.message;
  cams.clear();
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d c(2 * std::cos(i * 2 * M_PI / 3), 2 * std::sin(i * 2 * M_PI / 3), 1.5);
    cams.push_back(LookingAt("o" + std::to_string(i), c, c + Eigen::Vector3d(c.x(), c.y(), 0)));
  }
  findings = CheckRigPlausible(Rig(cams), "out.toml");
  ASSERT_EQ(findings.size(), 1u);
  EXPECT_EQ(findings[0].severity, RigFindingSeverity::kError);
  EXPECT_THAT(findings[0].message,
              AllOf(HasSubstr("out.toml: no two cameras look at a common region"),
                    HasSubstr("cam_from_world")));
  EXPECT_THAT(ErrorOf([&] { RequirePlausibleRig(Rig(cams), "out.toml"); }),
              HasSubstr("no two cameras"));
  // A parallel stereo pair (axes never meet) looks at a common region.
  const Rig stereo(
      {LookingAt("l", {0, 0, 1}, {0, 5, 1}), LookingAt("r", {0.3, 0, 1}, {0.3, 5, 1})});
  EXPECT_TRUE(CheckRigPlausible(stereo, "stereo").empty());
}

}  // namespace
}  // namespace hb
