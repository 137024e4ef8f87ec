#pragma once

// The mrcal problem a calibration solves (core/calibration/calibrate.cc builds
// and solves it; core/calibration/uncertainty.cc propagates its noise): the
// arrays mrcal_optimize and mrcal_optimizer_callback take. Internal to
// core/calibration.

#include <vector>

#include "core/calibration/board.h"
#include "core/calibration/uncertainty.h"
#include "core/camera.h"

namespace hb {
namespace calibration_internal {

struct MrcalProblem {
  LensModel lens;
  std::vector<double> intrinsics;            // C x NumParams
  std::vector<mrcal_pose_t> extrinsics;      // cameras 1..C-1, cam_from_ref
  std::vector<mrcal_pose_t> frames;          // used frames, ref_from_board
  std::vector<int> frame_of;                 // used frame -> observation frame index
  std::vector<mrcal_observation_board_t> observations;
  std::vector<mrcal_point3_t> pool;          // observations x corners; z < 0 = outlier or unseen
  std::vector<bool> seen;                    // pool entry was a seen corner
  std::vector<int> imager;                   // C x 2
  mrcal_calobject_warp_t warp{};
  mrcal_problem_selections_t selections{};   // of the last solve

  int NumCameras() const { return static_cast<int>(imager.size() / 2); }
  int NumObservations() const { return static_cast<int>(observations.size()); }
  int NumFrames() const { return static_cast<int>(frames.size()); }
};

// The constants every solve of handbench passes to mrcal.
mrcal_problem_constants_t ProblemConstants();

// mrcal's projection uncertainty of the solved problem (uncertainty.h) at
// `distance_m` (<= 0: the median camera-to-board distance) over a grid of
// `grid` points along each image's width. Throws hb::Error when mrcal fails.
ProjectionUncertainty ComputeProjectionUncertainty(const MrcalProblem& problem,
                                                   const BoardOptions& board, double distance_m,
                                                   int grid);

}  // namespace calibration_internal
}  // namespace hb
