#pragma once

// Board sequences for testing calibration against truth (docs/calibration.md
// "Tests"): poses of a calibration board moved in front of a known rig, and the
// true corner pixels of each view with seeded Gaussian noise (no rendering;
// synthetic/charuco.h renders images of the same poses).

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/calibration/board.h"
#include "core/camera.h"

namespace hb {

struct CalibrationSceneOptions {
  int frames = 100;            // board poses
  double spread_m = 0.3;       // board centre uniform within +-spread_m of the target per axis
  double max_tilt_deg = 45;    // board normal within this angle of the direction to a random camera
  double noise_px = 0.3;       // Gaussian pixel noise per coordinate
  int min_corners = 8;         // views with fewer visible corners are left empty
  uint64_t seed = 0;
};

// world_from_board per frame (board frame of BoardOptions::Corners(), printed
// face towards the board's -z): each faces a randomly chosen camera of `rig`
// within max_tilt_deg, rolled at random, centred near `target_in_world`.
std::vector<RigidTransform> CalibrationBoardPoses(const Rig& rig, const BoardOptions& board,
                                                  const Eigen::Vector3d& target_in_world,
                                                  const CalibrationSceneOptions& options);

// Every camera's view of every pose: the corners it sees (synthetic/rigs.h
// ViewCheck, printed face towards the camera) at their true pixels plus noise.
BoardObservations ProjectBoardViews(const Rig& rig, const BoardOptions& board,
                                    const std::vector<RigidTransform>& world_from_board,
                                    const CalibrationSceneOptions& options);

}  // namespace hb
