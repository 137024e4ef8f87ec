#include "core/calibration/seed.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <opencv2/calib3d.hpp>

#include "core/error.h"
#include "core/median.h"

namespace hb::calibration_internal {

namespace {

void ViewPoints(const BoardView& view, const std::vector<Eigen::Vector3d>& corners,
                std::vector<cv::Point3f>* object, std::vector<cv::Point2f>* image) {
  for (size_t k = 0; k < view.grid.size(); ++k) {
    if (view.grid[k].z() <= 0) continue;
    object->emplace_back(corners[k].x(), corners[k].y(), corners[k].z());
    image->emplace_back(view.grid[k].x(), view.grid[k].y());
  }
}

RigidTransform FromCv(const cv::Mat& rvec, const cv::Mat& tvec) {
  return RigidTransform(Eigen::Vector3d(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2)),
                        Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
}

// Intrinsics of one camera and the camera-from-board pose of each usable view.
void SeedCamera(const BoardObservations& obs, int c, const std::vector<bool>& usable,
                int max_seed_views, std::vector<double>* intrinsics,
                std::vector<std::optional<RigidTransform>>* cam_from_board) {
  const std::vector<Eigen::Vector3d> corners = obs.board.Corners();
  std::vector<int> frames;
  for (int f = 0; f < obs.NumFrames(); ++f)
    if (usable[f]) frames.push_back(f);
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  const size_t n = std::min<size_t>(frames.size(), std::max(max_seed_views, 4));
  for (size_t i = 0; i < n; ++i) {
    const int f = frames[i * frames.size() / n];
    object.emplace_back();
    image.emplace_back();
    ViewPoints(obs.views[c][f], corners, &object.back(), &image.back());
  }
  const cv::Size size(obs.image_sizes[c].x(), obs.image_sizes[c].y());
  cv::Mat K, dist;
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    cv::calibrateCamera(object, image, size, K, dist, rvecs, tvecs, cv::CALIB_FIX_K3);
  } catch (const cv::Exception& e) {
    HB_THROW("camera ", obs.cameras[c], ": OpenCV could not seed its intrinsics from ", n,
             " views: ", e.what());
  }
  *intrinsics = {K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2), K.at<double>(1, 2)};
  for (int k = 0; k < 5; ++k) intrinsics->push_back(dist.at<double>(k));
  cam_from_board->assign(obs.NumFrames(), std::nullopt);
  for (int f : frames) {
    std::vector<cv::Point3f> o;
    std::vector<cv::Point2f> p;
    ViewPoints(obs.views[c][f], corners, &o, &p);
    cv::Mat rvec, tvec;
    if (cv::solvePnP(o, p, K, dist, rvec, tvec)) (*cam_from_board)[f] = FromCv(rvec, tvec);
  }
}

// Distance between two poses for choosing a consistent one: metres + radians.
double PoseDistance(const RigidTransform& a, const RigidTransform& b) {
  const Eigen::AngleAxisd d(a.R().transpose() * b.R());
  return (a.t() - b.t()).norm() + std::abs(d.angle());
}

// Among the per-frame estimates, the one with the smallest median distance to the others.
RigidTransform MostConsistent(const std::vector<RigidTransform>& candidates) {
  double best = 1e300;
  size_t best_i = 0;
  for (size_t i = 0; i < candidates.size(); ++i) {
    std::vector<double> d;
    for (size_t j = 0; j < candidates.size(); ++j) d.push_back(PoseDistance(candidates[i], candidates[j]));
    const double m = MedianInPlace(&d);
    if (m < best) best = m, best_i = i;
  }
  return candidates[best_i];
}

using Poses = std::vector<std::vector<std::optional<RigidTransform>>>;  // [camera][frame]

int CoVisible(const Poses& poses, int a, int b) {
  int n = 0;
  for (size_t f = 0; f < poses[a].size(); ++f) n += poses[a][f] && poses[b][f];
  return n;
}

[[noreturn]] void ThrowDisconnected(const BoardObservations& obs, const std::vector<bool>& in_tree) {
  std::vector<std::string> reached, cut;
  for (int c = 0; c < obs.NumCameras(); ++c) (in_tree[c] ? reached : cut).push_back(obs.cameras[c]);
  HB_THROW("the camera graph is not connected: camera(s) ", Join(cut, ", "),
           " never see the board in the same frame as camera(s) ", Join(reached, ", "),
           ". Record frames in which the board is seen by both groups at once, or calibrate "
           "the groups separately.");
}

}  // namespace

Seed ComputeSeed(const BoardObservations& obs, const std::vector<std::vector<bool>>& usable,
                 int min_views, int max_seed_views) {
  const int C = obs.NumCameras();
  Seed seed;
  seed.intrinsics.resize(C);
  Poses cam_from_board(C);
  for (int c = 0; c < C; ++c) {
    const int n = static_cast<int>(std::count(usable[c].begin(), usable[c].end(), true));
    if (n < min_views)
      HB_THROW("camera ", obs.cameras[c], " sees the ", obs.board.Describe(), " in ", n,
               " usable view(s); at least ", min_views,
               " are needed. Check that the camera sees the board, that the board description "
               "matches the printed board, and that min_corners is not too high.");
    SeedCamera(obs, c, usable[c], max_seed_views, &seed.intrinsics[c], &cam_from_board[c]);
  }
  // Prim's algorithm from camera 0, heaviest edge first.
  std::vector<bool> in_tree(C, false);
  in_tree[0] = true;
  seed.cam_from_ref.assign(C, RigidTransform());
  for (int added = 1; added < C; ++added) {
    int best = 0, parent = -1, child = -1;
    for (int a = 0; a < C; ++a)
      for (int b = 0; b < C; ++b)
        if (in_tree[a] && !in_tree[b]) {
          const int w = CoVisible(cam_from_board, a, b);
          if (w > best) best = w, parent = a, child = b;
        }
    if (child < 0) ThrowDisconnected(obs, in_tree);
    std::vector<RigidTransform> candidates;
    for (int f = 0; f < obs.NumFrames(); ++f)
      if (cam_from_board[parent][f] && cam_from_board[child][f])
        candidates.push_back(*cam_from_board[child][f] * cam_from_board[parent][f]->Inverse());
    seed.cam_from_ref[child] = MostConsistent(candidates) * seed.cam_from_ref[parent];
    in_tree[child] = true;
    seed.tree.push_back({parent, child, best});
  }
  seed.ref_from_board.assign(obs.NumFrames(), std::nullopt);
  for (int f = 0; f < obs.NumFrames(); ++f) {
    int best_c = -1, best_n = 0;
    for (int c = 0; c < C; ++c)
      if (cam_from_board[c][f] && obs.views[c][f].Count() > best_n)
        best_n = obs.views[c][f].Count(), best_c = c;
    if (best_c >= 0)
      seed.ref_from_board[f] = seed.cam_from_ref[best_c].Inverse() * *cam_from_board[best_c][f];
  }
  return seed;
}

}  // namespace hb::calibration_internal
