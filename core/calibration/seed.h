#pragma once

// The seed of the joint solve (internal to core/calibration; docs/calibration.md
// "Seeding"): per camera, intrinsics from cv::calibrateCamera on a subset of its
// views and a board pose per view from cv::solvePnP; camera poses chained along
// a maximum spanning tree of the camera graph (edge weight = frames both
// cameras see), each edge's relative pose the most consistent one over the
// co-visible frames; per frame, the board pose from the camera that sees most
// of it. The reference frame is camera 0's.

#include <array>
#include <optional>
#include <vector>

#include "core/calibration/board.h"
#include "core/camera.h"

namespace hb::calibration_internal {

struct Seed {
  // Per camera: fx, fy, cx, cy, k1, k2, p1, p2, k3 (OpenCV's order).
  std::vector<std::vector<double>> intrinsics;
  std::vector<RigidTransform> cam_from_ref;     // per camera; [0] = identity
  std::vector<std::optional<RigidTransform>> ref_from_board;  // per frame; nullopt = frame unused
  std::vector<std::array<int, 3>> tree;         // (parent, child, co-visible frames)
};

// usable[c][f]: whether camera c's view of frame f takes part. Throws
// hb::Error when a camera has fewer than min_views usable views, when the
// camera graph is not connected (naming the cameras cut off), or when OpenCV
// cannot seed a camera.
Seed ComputeSeed(const BoardObservations& obs, const std::vector<std::vector<bool>>& usable,
                 int min_views, int max_seed_views);

}  // namespace hb::calibration_internal
