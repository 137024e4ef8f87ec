#include "synthetic/calibration_scene.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>

#include "core/angles.h"
#include "core/random.h"
#include "synthetic/rigs.h"

namespace hb {

std::vector<RigidTransform> CalibrationBoardPoses(const Rig& rig, const BoardOptions& board,
                                                  const Eigen::Vector3d& target_in_world,
                                                  const CalibrationSceneOptions& options) {
  Rng rng(DeriveSeed(options.seed, "calibration_board_poses"));
  const Eigen::Vector3d board_center(board.CornersX() - 1, board.CornersY() - 1, 0);
  std::vector<RigidTransform> poses;
  for (int f = 0; f < options.frames; ++f) {
    const Camera& cam = rig[rng.UniformInt(rig.size())];
    Eigen::Vector3d center = target_in_world;
    for (int k = 0; k < 3; ++k) center[k] += rng.Uniform(-options.spread_m, options.spread_m);
    const Eigen::Vector3d to_camera = (cam.CenterInWorld() - center).normalized();
    // Tilt the facing direction by up to max_tilt about a random perpendicular axis.
    Eigen::Vector3d axis = to_camera.cross(Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()));
    axis.normalize();
    const double tilt = DegToRad(rng.Uniform(0, options.max_tilt_deg));
    const Eigen::Vector3d facing = Eigen::AngleAxisd(tilt, axis) * to_camera;
    const Eigen::Vector3d z = -facing;
    Eigen::Vector3d x = z.cross(Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()));
    x.normalize();
    Eigen::Matrix3d R;
    R.col(0) = x;
    R.col(1) = z.cross(x);
    R.col(2) = z;
    poses.push_back(RigidTransform::FromRotationMatrix(R, center - R * (board_center * board.square_m / 2)));
  }
  return poses;
}

BoardObservations ProjectBoardViews(const Rig& rig, const BoardOptions& board,
                                    const std::vector<RigidTransform>& world_from_board,
                                    const CalibrationSceneOptions& options) {
  Rng rng(DeriveSeed(options.seed, "calibration_corner_noise"));
  BoardObservations out;
  out.board = board;
  for (const Camera& c : rig.cameras()) {
    out.cameras.push_back(c.name());
    out.image_sizes.emplace_back(c.width(), c.height());
  }
  out.views.resize(rig.size());
  const std::vector<Eigen::Vector3d> corners = board.Corners();
  for (size_t f = 0; f < world_from_board.size(); ++f) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06zu", f);
    out.frame_names.push_back(name);
    const RigidTransform& pose = world_from_board[f];
    for (size_t c = 0; c < rig.size(); ++c) {
      const ViewCheck check(rig[c]);
      const Eigen::Vector3d normal_away = pose.R().col(2);
      const bool facing = normal_away.dot(pose.t() - rig[c].CenterInWorld()) > 0;
      BoardView view;
      view.grid.assign(corners.size(), Eigen::Vector3d(-1, -1, -1));
      for (size_t k = 0; k < corners.size() && facing; ++k) {
        const auto px = check.Project(pose * corners[k]);
        if (!px) continue;
        view.grid[k] = Eigen::Vector3d(px->x() + rng.Normal(0, options.noise_px),
                                       px->y() + rng.Normal(0, options.noise_px), 1);
      }
      if (view.Count() < options.min_corners) view.grid.clear();
      out.views[c].push_back(std::move(view));
    }
  }
  return out;
}

}  // namespace hb
