// The same corners through Debian's mrcal-calibrate-cameras and through
// `handbench calibrate` give the same intrinsics and extrinsics
// (docs/calibration.md "Interoperability"). Skips without the tool.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "core/calibration/calibrate.h"
#include "core/error.h"
#include "core/rig_io.h"
#include "synthetic/calibration_scene.h"
#include "synthetic/rigs.h"
#include "tests/testing.h"

namespace hb {
namespace {

namespace fs = std::filesystem;

constexpr const char* kTool = "/usr/bin/mrcal-calibrate-cameras";

TEST(CalibrateInterop, SameCornersGiveTheSameRigAsMrcalCalibrateCameras) {
  if (!fs::exists(kTool)) GTEST_SKIP() << kTool << " is not installed";
  const SyntheticRig truth = MakeRig(RigPresetOptions());
  const Rig rig(std::vector<Camera>(truth.rig.cameras().begin(), truth.rig.cameras().begin() + 4));
  CalibrationSceneOptions o;
  o.frames = 60;
  o.noise_px = 0.15;
  o.seed = 11;
  const BoardOptions board;
  const BoardObservations obs =
      ProjectBoardViews(rig, board, CalibrationBoardPoses(rig, board, truth.target_in_world, o), o);
  hb::testing::TempDir dir;
  WriteCornersVnl(obs, dir.File("corners.vnl"));
  std::ostringstream cmd;
  cmd << "cd " << dir.path() << " && " << kTool
      << " --corners-cache corners.vnl --lensmodel LENSMODEL_OPENCV8 --focal 1800"
      << " --object-spacing " << board.square_m << " --object-width-n " << board.CornersX()
      << " --object-height-n " << board.CornersY() << " --imagersize 2048 1536 --outdir mrcal";
  for (const std::string& c : obs.cameras) cmd << " '" << CornersVnlGlob(c) << "'";
  std::string output;
  fs::create_directories(dir.File("mrcal"));
  ASSERT_EQ(hb::testing::RunCommand(cmd.str(), &output), 0) << output;
  const Rig theirs = ReadRig(dir.File("mrcal"));  // camera-0 ... camera-3, camera 0 at the reference
  const CalibrationResult ours = Calibrate(obs, CalibrationOptions());
  ASSERT_EQ(theirs.size(), ours.rig.size());
  double focal = 0, centre = 0, distortion = 0, position = 0, rotation = 0;
  for (size_t c = 0; c < theirs.size(); ++c) {
    const std::vector<double>& a = ours.rig[c].intrinsics();
    const std::vector<double>& b = theirs[c].intrinsics();
    focal = std::max({focal, std::abs(a[0] / b[0] - 1), std::abs(a[1] / b[1] - 1)});
    centre = std::max({centre, std::abs(a[2] - b[2]), std::abs(a[3] - b[3])});
    for (size_t k = 4; k < a.size(); ++k) distortion = std::max(distortion, std::abs(a[k] - b[k]));
    position = std::max(position, (ours.rig[c].CenterInWorld() - theirs[c].CenterInWorld()).norm());
    rotation = std::max(rotation, Eigen::AngleAxisd(ours.rig[c].cam_from_world().R().transpose() *
                                                    theirs[c].cam_from_world().R())
                                      .angle() * 180 / M_PI);
  }
  std::cout << "handbench vs mrcal-calibrate-cameras, worst of 4 cameras: focal " << 100 * focal
            << "%, principal point " << centre << " px, distortion coefficient " << distortion
            << ", position " << 1000 * position << " mm, rotation " << rotation << " deg\n";
  // The same problem solved by the same library: the optima agree to far
  // below the noise (measured: 1e-9 relative focal, 1e-5 px, 1e-8 m, 1e-6 deg).
  EXPECT_LT(focal, 1e-6);
  EXPECT_LT(centre, 1e-3);
  EXPECT_LT(position, 1e-6);
  EXPECT_LT(rotation, 1e-4);
  // Same RMS as the tool reports.
  const size_t at = output.find("## RMS error: ", output.rfind("final, full optimization"));
  ASSERT_NE(at, std::string::npos) << output;
  EXPECT_NEAR(ours.rms_px, std::atof(output.c_str() + at + 14), 1e-3);

  // Projection uncertainty: mrcal.projection_uncertainty (python3-mrcal) on
  // the tool's .cameramodel files (they carry the optimization inputs) at the
  // same pixels and distance as handbench's, on the same optimum.
  const char* kPython = "/usr/bin/python3";
  std::string probe;
  if (hb::testing::RunCommand(StrCat(kPython, " -c 'import mrcal'"), &probe) != 0) {
    std::cout << "python3-mrcal is not installed: uncertainty not compared\n";
    return;
  }
  ASSERT_TRUE(ours.uncertainty.computed()) << ours.uncertainty.skipped;
  const double d = ours.uncertainty.distance_m;
  const std::vector<Eigen::Vector2d> pixels = {
      {1023.5, 767.5}, {0, 0}, {2047, 1535}, {300, 1200}, {1700, 250}, {1024, 100}};
  std::ostringstream py;
  py << "import mrcal, numpy as np\n"
     << "q = np.array([";
  for (const Eigen::Vector2d& q : pixels) py << "[" << q.x() << ", " << q.y() << "],";
  py << "])\n"
     << "for i in range(" << theirs.size() << "):\n"
     << "    m = mrcal.cameramodel('" << dir.File("mrcal") << "/camera-%d.cameramodel' % i)\n"
     << "    p = mrcal.unproject(q, *m.intrinsics(), normalize=True) * " << FormatDouble(d) << "\n"
     << "    s = mrcal.projection_uncertainty(p, m, what='worstdirection-stdev')\n"
     << "    print(' '.join('%.12g' % v for v in s))\n";
  {
    std::ofstream f(dir.File("uncertainty.py"));
    f << py.str();
  }
  std::string mrcal_out;
  ASSERT_EQ(hb::testing::RunCommand(StrCat(kPython, " ", dir.File("uncertainty.py")), &mrcal_out), 0)
      << mrcal_out;
  std::istringstream in(mrcal_out);
  double worst_relative = 0;
  for (size_t c = 0; c < theirs.size(); ++c)
    for (size_t k = 0; k < pixels.size(); ++k) {
      double theirs_px = 0;
      ASSERT_TRUE(in >> theirs_px) << mrcal_out;
      const double ours_px = ours.uncertainty.WorstDirectionStdevPx(static_cast<int>(c), pixels[k], d);
      worst_relative = std::max(worst_relative, std::abs(ours_px / theirs_px - 1));
      EXPECT_NEAR(ours_px / theirs_px, 1.0, 1e-3)
          << "camera " << c << " pixel (" << pixels[k].transpose() << "): handbench " << ours_px
          << " px, mrcal " << theirs_px << " px";
    }
  std::cout << "projection uncertainty at " << d << " m, " << pixels.size() << " pixels x "
            << theirs.size() << " cameras: worst relative difference to "
            << "mrcal.projection_uncertainty " << worst_relative << "\n";
}

}  // namespace
}  // namespace hb
