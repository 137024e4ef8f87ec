#include "synthetic/charuco.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/random.h"
#include "synthetic/lens_rays.h"

namespace hb {

const OptionFields<CharucoBoardOptions>& CharucoBoardOptions::Fields() {
  using O = CharucoBoardOptions;
  static const auto* f =
      &(*new OptionFields<O>("CharucoBoardOptions"))
           .Add("margin_m", &O::margin_m, "m", "white border around the squares",
                Rule::NonNegative())
           .Add("pixels_per_square", &O::pixels_per_square, "px",
                "texture resolution per square side", Rule::Range(8, 1000));
  return *f;
}

void CharucoBoardOptions::Check() const {
  board.Check();
  if (!board.IsCharuco())
    HB_THROW("BoardOptions::type = ", board.type,
             ". Violated constraint: type == charuco (a CharucoBoard renders ChArUco boards)");
  Fields().Check(*this);
}

const OptionFields<CharucoRenderOptions>& CharucoRenderOptions::Fields() {
  using O = CharucoRenderOptions;
  static const auto* f =
      &(*new OptionFields<O>("CharucoRenderOptions"))
           .Add("supersample", &O::supersample, "", "sub-pixels per pixel side",
                Rule::Range(1, 8))
           .Add("ray_grid_px", &O::ray_grid_px, "px", "spacing of exact unprojections",
                Rule::Range(0.25, 64))
           .Add("blur_sigma_px", &O::blur_sigma_px, "px", "Gaussian blur sigma; 0 = none",
                Rule::Range(0, 20))
           .Add("noise_sigma", &O::noise_sigma, "grey levels", "Gaussian noise sigma; 0 = none",
                Rule::Range(0, 100))
           .Add("background", &O::background, "grey levels", "grey where no board is seen",
                Rule::Range(0, 255))
           .Add("board_white", &O::board_white, "grey levels", "grey of the board's white",
                Rule::Range(0, 255))
           .Add("board_black", &O::board_black, "grey levels", "grey of the board's black",
                Rule::Range(0, 255))
           .Add("seed", &O::seed, "", "seed of the noise");
  return *f;
}

void CharucoRenderOptions::Check() const { Fields().Check(*this); }

namespace {

CharucoBoardAdapter MakeAdapter(const CharucoBoardOptions& o) {
  o.Check();
  const BoardOptions& b = o.board;
  return CharucoBoardAdapter(b.squares_x, b.squares_y, b.square_m, b.marker_m, b.dictionary);
}

}  // namespace

CharucoBoard::CharucoBoard(const CharucoBoardOptions& options)
    : options_(options), adapter_(MakeAdapter(options)) {
  corners_in_board_ = adapter_.ChessboardCorners();
  const int pps = options.pixels_per_square;
  texels_per_m_ = pps / options.board.square_m;
  margin_px_ = static_cast<int>(std::lround(options.margin_m * texels_per_m_));
  const cv::Mat drawn =
      adapter_.Draw(options.board.squares_x * pps, options.board.squares_y * pps);
  cv::copyMakeBorder(drawn, texture_, margin_px_, margin_px_, margin_px_, margin_px_,
                     cv::BORDER_CONSTANT, cv::Scalar(255));
}

Eigen::Vector2d CharucoBoard::TextureFromBoard(const Eigen::Vector2d& xy_in_board) const {
  // Square edges of the drawn board fall on texel edges: board x = 0 is the
  // left edge of texel column margin_px_, i.e. centre coordinate -0.5 there.
  return xy_in_board * texels_per_m_ + Eigen::Vector2d::Constant(margin_px_ - 0.5);
}

CharucoView CharucoBoard::Render(const Camera& camera, const RigidTransform& world_from_board,
                                 const CharucoRenderOptions& options) const {
  options.Check();
  const int w = camera.width(), h = camera.height();
  const int k = options.supersample;

  const LensRays lens_rays(camera, options.ray_grid_px);
  const RigidTransform board_from_cam = (camera.cam_from_world() * world_from_board).Inverse();
  const Eigen::Vector3d origin = board_from_cam.t();  // camera centre in the board frame
  const Eigen::Matrix3d& rotation = board_from_cam.R();
  // The printed face is seen from z < 0; from behind, the board is not drawn.
  const bool front_side = origin.z() < 0;

  // Texture with the board's grey levels; samples off it get the background.
  cv::Mat texture;
  texture_.convertTo(texture, CV_32F, (options.board_white - options.board_black) / 255.0,
                     options.board_black);

  cv::Mat image(h, w, CV_32F);
  const float kMiss = -1e6f;
  const int band_rows = 16;
  cv::Mat map_x, map_y, sampled, reduced;
  for (int v0 = 0; v0 < h; v0 += band_rows) {
    const int rows = std::min(band_rows, h - v0);
    map_x.create(rows * k, w * k, CV_32F);
    map_y.create(rows * k, w * k, CV_32F);
    for (int r = 0; r < rows * k; ++r) {
      float* mx = map_x.ptr<float>(r);
      float* my = map_y.ptr<float>(r);
      const double y = v0 + (r + 0.5) / k - 0.5;
      for (int c = 0; c < w * k; ++c) {
        mx[c] = my[c] = kMiss;
        if (!front_side) continue;
        const double x = (c + 0.5) / k - 0.5;
        const Eigen::Vector3d d = rotation * lens_rays.Ray(x, y);
        if (!(d.z() > 0) && !(d.z() < 0)) continue;  // NaN or parallel to the board
        const double t = -origin.z() / d.z();
        if (!(t > 0)) continue;
        const Eigen::Vector2d tex =
            TextureFromBoard(Eigen::Vector2d(origin.x() + t * d.x(), origin.y() + t * d.y()));
        if (std::abs(tex.x()) > 1e6 || std::abs(tex.y()) > 1e6) continue;
        mx[c] = static_cast<float>(tex.x());
        my[c] = static_cast<float>(tex.y());
      }
    }
    cv::remap(texture, sampled, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
              cv::Scalar(options.background));
    // Box filter over each pixel's k x k sub-pixels.
    cv::resize(sampled, reduced, cv::Size(w, rows), 0, 0, cv::INTER_AREA);
    reduced.copyTo(image.rowRange(v0, v0 + rows));
  }

  if (options.blur_sigma_px > 0)
    cv::GaussianBlur(image, image, cv::Size(0, 0), options.blur_sigma_px, options.blur_sigma_px,
                     cv::BORDER_REFLECT);
  CharucoView view;
  view.image.create(h, w, CV_8UC1);
  Rng rng(options.seed);
  for (int v = 0; v < h; ++v) {
    const float* in = image.ptr<float>(v);
    uint8_t* out = view.image.ptr<uint8_t>(v);
    for (int u = 0; u < w; ++u) {
      double value = in[u];
      if (options.noise_sigma > 0) value += options.noise_sigma * rng.Normal();
      out[u] = static_cast<uint8_t>(std::clamp(std::lround(value), 0L, 255L));
    }
  }

  // Ground truth.
  if (front_side) {
    for (size_t id = 0; id < corners_in_board_.size(); ++id) {
      const Eigen::Vector3d p_in_world = world_from_board * corners_in_board_[id];
      if (!camera.InFront(p_in_world)) continue;
      const Eigen::Vector2d pixel = camera.Project(p_in_world);
      if (!pixel.allFinite() || !camera.InImage(pixel)) continue;
      const Eigen::Vector3d to_point =
          (camera.cam_from_world() * p_in_world).normalized();
      Eigen::Vector3d back;
      try {
        back = camera.Unproject(pixel);
      } catch (const Error&) {
        continue;
      }
      if (!(std::acos(std::clamp(back.normalized().dot(to_point), -1.0, 1.0)) < 1e-6)) continue;
      view.corner_ids.push_back(static_cast<int>(id));
      view.corners_px.push_back(pixel);
    }
  }
  return view;
}

std::vector<double> CornerErrors(const CharucoDetection& detection, const CharucoView& truth,
                                 double* rms_px) {
  std::map<int, Eigen::Vector2d> true_px;
  for (size_t i = 0; i < truth.corner_ids.size(); ++i)
    true_px[truth.corner_ids[i]] = truth.corners_px[i];
  std::vector<double> errors;
  double sum_sq = 0;
  for (size_t i = 0; i < detection.corner_ids.size(); ++i) {
    const auto it = true_px.find(detection.corner_ids[i]);
    if (it == true_px.end()) continue;
    errors.push_back((detection.corners_px[i] - it->second).norm());
    sum_sq += errors.back() * errors.back();
  }
  if (rms_px)
    *rms_px = errors.empty() ? std::numeric_limits<double>::quiet_NaN()
                             : std::sqrt(sum_sq / errors.size());
  return errors;
}

}  // namespace hb
