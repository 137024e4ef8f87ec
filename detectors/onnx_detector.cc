#include "detectors/onnx_detector.h"

#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/error.h"
#include "detectors/frame_source.h"
#include "detectors/precomputed.h"

namespace hb {

namespace fs = std::filesystem;

namespace {


// A relative model path: the experiment file's directory first, then the
// working directory (as the experiment's own paths).
std::string ResolveModel(const std::string& model, const std::string& config_dir) {
  const fs::path p(model);
  if (p.is_absolute() || config_dir.empty()) return p.lexically_normal().string();
  std::error_code ec;
  const fs::path near = fs::path(config_dir) / p;
  if (fs::exists(near, ec)) return near.lexically_normal().string();
  return p.lexically_normal().string();
}

PrecomputedOptions BoxOptions(const OnnxDetectorOptions& o) {
  PrecomputedOptions b;
  b.format = o.box_format;
  b.path = o.box_path;
  b.layout = o.box_file_keypoints.empty() ? o.box_layout : "";
  b.file_keypoints = o.box_file_keypoints;
  b.person = o.box_person;
  b.person_min_confidence = o.box_min_confidence;
  return b;
}

// The keypoint set the box detector reads into: the file's own names.
KeypointSet BoxKeypointSet(const OnnxDetectorOptions& o) {
  const std::vector<std::string> names =
      o.box_file_keypoints.empty() ? PrecomputedLayout(o.box_layout) : o.box_file_keypoints;
  return KeypointSet("onnx_box", names, {});
}

std::vector<std::string> ModelKeypoints(const OnnxDetectorOptions& o) {
  return o.model_keypoints.empty() ? KeypointSet::Builtin("hand_21").names() : o.model_keypoints;
}

std::string ShapeText(const cv::Mat& m) {
  std::vector<std::string> d;
  for (int i = 0; i < m.dims; ++i) d.push_back(std::to_string(m.size[i]));
  return "[" + Join(d, ", ") + "]";
}

// Crop boxes: extent of points, then dilation and clamping.
struct Box {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

bool Extent(const std::vector<Detection2D>& points, double min_confidence, Box* box) {
  bool any = false;
  for (const Detection2D& d : points) {
    if (d.IsMissing() || d.confidence < min_confidence) continue;
    if (!any) {
      *box = {d.u, d.v, d.u, d.v};
      any = true;
    } else {
      box->x0 = std::min(box->x0, d.u);
      box->y0 = std::min(box->y0, d.v);
      box->x1 = std::max(box->x1, d.u);
      box->y1 = std::max(box->y1, d.v);
    }
  }
  return any;
}

// The network and what its outputs are.
struct Network {
  cv::dnn::Net net;
  std::vector<std::string> outputs;  // simcc: x, y; heatmap: one
  bool simcc = true;
};

}  // namespace

CropTransform MakeCrop(double x0, double y0, double x1, double y1, double padding, int width,
                       int height) {
  CropTransform t;
  t.centre_x = 0.5 * (x0 + x1);
  t.centre_y = 0.5 * (y0 + y1);
  double w = (x1 - x0) * padding, h = (y1 - y0) * padding;
  const double aspect = static_cast<double>(width) / height;
  if (w > h * aspect)
    h = w / aspect;
  else
    w = h * aspect;
  t.width = width;
  t.height = height;
  t.scale = w > 0 ? width / w : 1.0;
  return t;
}

double DecodeSimcc(const float* x_bins, int nx, const float* y_bins, int ny, double split_ratio,
                   double* x, double* y) {
  // First maximum on ties (numpy's argmax, as MMPose's get_simcc_maximum).
  const int ix = static_cast<int>(std::max_element(x_bins, x_bins + nx) - x_bins);
  const int iy = static_cast<int>(std::max_element(y_bins, y_bins + ny) - y_bins);
  *x = ix / split_ratio;
  *y = iy / split_ratio;
  return std::min(x_bins[ix], y_bins[iy]);
}

double DecodeHeatmap(const float* heatmap, int w, int h, const std::string& refine,
                     int blur_kernel, double* x, double* y) {
  const int i = static_cast<int>(std::max_element(heatmap, heatmap + w * h) - heatmap);
  const int px = i % w, py = i / w;
  const double score = heatmap[i];
  *x = px;
  *y = py;
  auto at = [&](const float* m, int xx, int yy) { return static_cast<double>(m[yy * w + xx]); };
  if (refine == "quarter_offset") {
    // HRNet / MMPose refine_keypoints: inside the border, a quarter pixel
    // towards the higher neighbour on each axis.
    if (px > 0 && px < w - 1 && py > 0 && py < h - 1) {
      const double dx = at(heatmap, px + 1, py) - at(heatmap, px - 1, py);
      const double dy = at(heatmap, px, py + 1) - at(heatmap, px, py - 1);
      *x += 0.25 * ((dx > 0) - (dx < 0));
      *y += 0.25 * ((dy > 0) - (dy < 0));
    }
  } else if (refine == "dark") {
    // DARK (Zhang et al. 2020; MMPose refine_keypoints_dark): blur, keep the
    // maximum, log, then one Newton step from the derivatives by central
    // differences (second derivatives over 2 px).
    cv::Mat m(h, w, CV_32F, const_cast<float*>(heatmap));
    cv::Mat blurred;
    cv::GaussianBlur(m, blurred, cv::Size(blur_kernel, blur_kernel), 0, 0, cv::BORDER_CONSTANT);
    double old_max = 0, new_max = 0;
    cv::minMaxLoc(m, nullptr, &old_max);
    cv::minMaxLoc(blurred, nullptr, &new_max);
    if (new_max > 0) blurred *= old_max / new_max;
    cv::Mat logm;
    cv::max(blurred, 1e-3, blurred);
    cv::min(blurred, 50.0, blurred);
    cv::log(blurred, logm);
    const float* L = logm.ptr<float>();
    if (px > 1 && px < w - 2 && py > 1 && py < h - 2) {
      const double dx = 0.5 * (at(L, px + 1, py) - at(L, px - 1, py));
      const double dy = 0.5 * (at(L, px, py + 1) - at(L, px, py - 1));
      const double dxx = 0.25 * (at(L, px + 2, py) - 2 * at(L, px, py) + at(L, px - 2, py));
      const double dyy = 0.25 * (at(L, px, py + 2) - 2 * at(L, px, py) + at(L, px, py - 2));
      const double dxy = 0.25 * (at(L, px + 1, py + 1) - at(L, px + 1, py - 1) -
                                 at(L, px - 1, py + 1) + at(L, px - 1, py - 1));
      const double det = dxx * dyy - dxy * dxy;
      if (det != 0) {
        *x -= (dyy * dx - dxy * dy) / det;
        *y -= (-dxy * dx + dxx * dy) / det;
      }
    }
  }
  return score;
}

const OptionFields<OnnxDetectorOptions>& OnnxDetectorOptions::Fields() {
  using O = OnnxDetectorOptions;
  static const auto* f =
      &(*new OptionFields<O>("OnnxDetectorOptions"))
           .Add("model", &O::model, "",
                "the .onnx file (relative: to the experiment's directory, else the working one)",
                Rule::NonEmpty())
           .Add("decoder", &O::decoder, "", "output decoding: auto (2 outputs simcc, 1 heatmap)",
                Rule::OneOf({"auto", "simcc", "heatmap"}))
           .Add("input_width", &O::input_width, "px", "network input width", Rule::AtLeast(1))
           .Add("input_height", &O::input_height, "px", "network input height", Rule::AtLeast(1))
           .Add("simcc_split_ratio", &O::simcc_split_ratio, "",
                "simcc: bins per input pixel (RTMPose 2.0)", Rule::Positive())
           .Add("heatmap_refine", &O::heatmap_refine, "",
                "heatmap: sub-pixel refinement of the argmax",
                Rule::OneOf({"quarter_offset", "dark", "none"}))
           .Add("dark_blur_kernel", &O::dark_blur_kernel, "px",
                "dark: Gaussian blur kernel size (odd)", Rule::AtLeast(1))
           .Add("mean", &O::mean, "", "per-channel mean subtracted (network channel order)")
           .Add("std", &O::stdev, "", "per-channel divisor after the mean", Rule::Positive())
           .Add("bgr_to_rgb", &O::bgr_to_rgb, "", "feed RGB (true) or BGR (false)")
           .Add("model_keypoints", &O::model_keypoints, "",
                "names of the model's keypoints in output order ([] = hand_21)")
           .Add("box_format", &O::box_format, "", "box detector: precomputed format",
                Rule::OneOf({"openpose_json", "mmpose_json", "csv", "handbench_h5", "sleap_h5",
                             "dlc_csv", "dlc_h5"}))
           .Add("box_path", &O::box_path, "",
                "box detector: detections per camera, {camera} = name, relative to the trial",
                Rule::NonEmpty())
           .Add("box_layout", &O::box_layout, "", "box detector: keypoint layout of its files")
           .Add("box_file_keypoints", &O::box_file_keypoints, "",
                "box detector: keypoint names in file order (overrides box_layout)")
           .Add("box_person", &O::box_person, "", "box detector: person selection",
                Rule::OneOf({"cross_view", "highest_confidence"}))
           .Add("box_keypoints", &O::box_keypoints, "",
                "box detector keypoints whose extent is the box ([] = all)")
           .Add("box_min_confidence", &O::box_min_confidence, "",
                "keypoints below this do not span a box", Rule::UnitInterval())
           .Add("box_dilation_px", &O::box_dilation_px, "px",
                "added to the box on every side (paper: 60)", Rule::NonNegative())
           .Add("box_padding", &O::box_padding, "", "box size factor (MMPose: 1.25)",
                Rule::Positive())
           .Add("box_reproject", &O::box_reproject, "",
                "no box from the box detector: reproject the previous frame's 3D estimate "
                "(keypoints found by >= 2 cameras)")
           .Add("box_track", &O::box_track, "",
                "no box from the box detector (nor reprojected): use the previous frame's own "
                "keypoints")
           .Add("box_outside", &O::box_outside, "",
                "a box entirely outside the image: skip (frame missing) or error",
                Rule::OneOf({"skip", "error"}))
           .Add("batch_size", &O::batch_size, "", "crops per network call", Rule::AtLeast(1))
           .Add("min_confidence", &O::min_confidence, "",
                "detections below this confidence become missing", Rule::UnitInterval())
           .Add("progress", &O::progress, "", "progress line on a terminal");
  return *f;
}

void OnnxDetectorOptions::Check() const {
  Fields().Check(*this);
  if (mean.size() != 3)
    HB_THROW("OnnxDetectorOptions::mean has ", mean.size(),
             " values. Violated constraint: 3 values (one per channel)");
  if (stdev.size() != 3)
    HB_THROW("OnnxDetectorOptions::std has ", stdev.size(),
             " values. Violated constraint: 3 values (one per channel)");
  if (dark_blur_kernel % 2 == 0)
    HB_THROW("OnnxDetectorOptions::dark_blur_kernel = ", dark_blur_kernel,
             ". Violated constraint: odd");
  const std::vector<std::string> mk = ModelKeypoints(*this);
  if (std::set<std::string>(mk.begin(), mk.end()).size() != mk.size())
    HB_THROW("OnnxDetectorOptions::model_keypoints has a name twice. Violated constraint: unique");
  BoxOptions(*this).Check();
  const KeypointSet box_set = BoxKeypointSet(*this);
  const std::vector<std::string>& box_names = box_set.names();
  for (const std::string& k : box_keypoints)
    if (std::find(box_names.begin(), box_names.end(), k) == box_names.end())
      HB_THROW("OnnxDetectorOptions::box_keypoints: '", k, "' is not a keypoint of the box ",
               box_file_keypoints.empty() ? "layout " + box_layout : std::string("file_keypoints"),
               " (", Join(box_set.names(), ", "), ")");
}

OnnxDetector::OnnxDetector(OnnxDetectorOptions options) : options_(std::move(options)) {
  options_.Check();
}

std::vector<std::string> OnnxDetector::ResourcePaths(const DetectorInput& input) const {
  std::vector<std::string> out = {ResolveModel(options_.model, input.config_dir)};
  const PrecomputedDetector box(BoxOptions(options_));
  for (const std::string& p : box.ResourcePaths(input)) out.push_back(p);
  return out;
}

Observations2D OnnxDetector::Detect(const DetectorInput& input) const {
  return DetectWithNotes(input, nullptr);
}

namespace {

// The network, readable, and what its outputs are.
Network LoadNetwork(const OnnxDetectorOptions& o, const std::string& model_path) {
  Network network;
  std::error_code ec;
  if (!fs::is_regular_file(model_path, ec))
    HB_THROW("onnx: model ", model_path, ": no such file (model: ", o.model, ")");
  try {
    network.net = cv::dnn::readNetFromONNX(model_path);
  } catch (const cv::Exception& e) {
    HB_THROW("onnx: model ", model_path, ": not an ONNX model OpenCV's dnn can read: ", e.what());
  }
  if (network.net.empty()) HB_THROW("onnx: model ", model_path, ": OpenCV read an empty network");
  network.net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  network.net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  network.outputs = network.net.getUnconnectedOutLayersNames();
  const std::string decoder =
      o.decoder != "auto" ? o.decoder : network.outputs.size() == 2 ? "simcc" : "heatmap";
  network.simcc = decoder == "simcc";
  const size_t want = network.simcc ? 2 : 1;
  if (network.outputs.size() != want)
    HB_THROW("onnx: model ", model_path, " has ", network.outputs.size(), " outputs (",
             Join(network.outputs, ", "), "); decoder ", decoder, " needs ", want,
             network.simcc ? " (simcc_x, simcc_y)" : " (the heatmaps)");
  if (network.simcc) {
    // MMDeploy names them simcc_x and simcc_y; otherwise the order is x, y.
    const auto& n = network.outputs;
    if (std::find(n.begin(), n.end(), "simcc_x") != n.end() &&
        std::find(n.begin(), n.end(), "simcc_y") != n.end())
      network.outputs = {"simcc_x", "simcc_y"};
  }
  return network;
}

// Crops waiting for the network; Run() passes them through it at once and
// decodes each crop's keypoints into the detections (image pixels). A crop's
// result does not depend on the other crops of its batch.
class CropBatch {
 public:
  struct Crop {
    int t = 0, c = 0;
    CropTransform crop;
    cv::Mat input;  // CV_32FC3, H x W, normalised
    const std::string* video = nullptr;
  };
  CropBatch(const OnnxDetectorOptions& o, Network* network, const std::string& model_path,
            const std::vector<int>& from_model, int num_model_keypoints, Observations2D* out)
      : o_(o), network_(*network), model_path_(model_path), from_model_(from_model),
        K_(num_model_keypoints), out_(*out) {}
  void Add(Crop crop) {
    pending_.push_back(std::move(crop));
    if (static_cast<int>(pending_.size()) >= o_.batch_size) Run();
  }
  void Run() {
    if (pending_.empty()) return;
    const std::vector<cv::Mat> results = Forward();
    for (size_t n = 0; n < pending_.size(); ++n) Decode(results, static_cast<int>(n));
    pending_.clear();
  }

 private:
  std::vector<cv::Mat> Forward() {
    const int N = static_cast<int>(pending_.size()), W = o_.input_width, H = o_.input_height;
    const int dims[4] = {N, 3, H, W};
    cv::Mat blob(4, dims, CV_32F);
    for (int n = 0; n < N; ++n) {
      std::vector<cv::Mat> planes;
      for (int ch = 0; ch < 3; ++ch) planes.emplace_back(H, W, CV_32F, blob.ptr<float>(n, ch));
      cv::split(pending_[n].input, planes);
    }
    const Crop &first = pending_.front(), &last = pending_.back();
    const bool one_camera = std::all_of(pending_.begin(), pending_.end(),
                                        [&](const Crop& p) { return p.c == first.c; });
    std::vector<cv::Mat> results;
    try {
      network_.net.setInput(blob);
      network_.net.forward(results, network_.outputs);
    } catch (const cv::Exception& e) {
      HB_THROW("onnx: model ", model_path_, " does not accept input [", N, ", 3, ", H, ", ", W,
               "] (input_height x input_width = ", H, "x", W, "; frames ", first.t, "..", last.t,
               " of ", *first.video, one_camera ? "" : " and the other cameras' videos", "): ",
               e.what());
    }
    CheckShapes(results, N);
    return results;
  }
  // Shapes: simcc [N][K][W*r] and [N][K][H*r]; heatmap [N][K][h][w].
  void CheckShapes(const std::vector<cv::Mat>& results, int N) const {
    const int K = K_, W = o_.input_width, H = o_.input_height;
    const Crop& first = pending_.front();
    auto bad_shape = [&](const cv::Mat& m, const std::string& name, const std::string& want) {
      HB_THROW("onnx: model ", model_path_, ": output '", name, "' has shape ", ShapeText(m),
               ", expected ", want, " for a batch of ", N, " (", *first.video, ", frame ", first.t,
               ")");
    };
    if (network_.simcc) {
      const int nx = static_cast<int>(std::lround(W * o_.simcc_split_ratio));
      const int ny = static_cast<int>(std::lround(H * o_.simcc_split_ratio));
      const std::string ratio = FormatDouble(o_.simcc_split_ratio);
      if (results[0].dims != 3 || results[0].size[0] != N || results[0].size[1] != K ||
          results[0].size[2] != nx)
        bad_shape(results[0], network_.outputs[0],
                  StrCat("[", N, ", ", K, ", ", nx, "] (K = model_keypoints, ", W,
                         " px x simcc_split_ratio ", ratio, ")"));
      if (results[1].dims != 3 || results[1].size[0] != N || results[1].size[1] != K ||
          results[1].size[2] != ny)
        bad_shape(results[1], network_.outputs[1],
                  StrCat("[", N, ", ", K, ", ", ny, "] (K = model_keypoints, ", H,
                         " px x simcc_split_ratio ", ratio, ")"));
    } else {
      const cv::Mat& m = results[0];
      if (m.dims != 4 || m.size[0] != N || m.size[1] != K || m.size[2] < 1 || m.size[3] < 1)
        bad_shape(m, network_.outputs[0], StrCat("[", N, ", ", K, ", h, w] (K = model_keypoints)"));
    }
  }
  void Decode(const std::vector<cv::Mat>& results, int n) {
    const Crop& p = pending_[n];
    const int W = o_.input_width, H = o_.input_height;
    const int nx = static_cast<int>(std::lround(W * o_.simcc_split_ratio));
    const int ny = static_cast<int>(std::lround(H * o_.simcc_split_ratio));
    for (size_t j = 0; j < from_model_.size(); ++j) {
      const int k = from_model_[j];
      if (k < 0) continue;
      double x = 0, y = 0, score = 0;
      if (network_.simcc) {
        score = DecodeSimcc(results[0].ptr<float>(n, k), nx, results[1].ptr<float>(n, k), ny,
                            o_.simcc_split_ratio, &x, &y);
      } else {
        const cv::Mat& m = results[0];
        const int h = m.size[2], w = m.size[3];
        score = DecodeHeatmap(m.ptr<float>(n, k), w, h, o_.heatmap_refine, o_.dark_blur_kernel,
                              &x, &y);
        // MMPose: heatmap -> input by input_size / heatmap_size.
        x *= static_cast<double>(W) / w;
        y *= static_cast<double>(H) / h;
      }
      if (!(score > 0) || !std::isfinite(x) || !std::isfinite(y)) continue;
      const double conf = std::min(score, 1.0);
      if (conf < o_.min_confidence) continue;
      out_.Set(p.t, p.c, static_cast<int>(j), p.crop.ToImageX(x), p.crop.ToImageY(y), conf);
    }
  }

  const OnnxDetectorOptions& o_;
  Network& network_;
  const std::string& model_path_;
  const std::vector<int>& from_model_;
  const int K_;
  Observations2D& out_;
  std::vector<Crop> pending_;
};

// The point nearest, in the least-squares sense, to rays o_k + s d_k (d_k
// unit): sum_k (I - d_k d_k^T) (x - o_k) = 0. False for fewer than two rays
// or rays too close to parallel (the normal matrix's smallest eigenvalue
// below 1e-6: less than 0.06 deg between them).
bool NearestPointToRays(const std::vector<Eigen::Vector3d>& origins,
                        const std::vector<Eigen::Vector3d>& directions, Eigen::Vector3d* x) {
  if (origins.size() < 2) return false;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < origins.size(); ++k) {
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - directions[k] * directions[k].transpose();
    A += P;
    b += P * origins[k];
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
  if (eig.eigenvalues()(0) < 1e-6) return false;
  *x = A.ldlt().solve(b);
  return x->allFinite();
}

// The box of camera c from the previous frame's 3D estimate: each keypoint
// that at least two cameras found at frame t_prev (confidence >=
// min_confidence) is placed at the point nearest to their rays and projected
// into camera c (when in front of it). False when no keypoint projects.
bool ReprojectedBox(const Rig& rig, const Observations2D& out, int t_prev, size_t c,
                    double min_confidence, Box* box) {
  std::vector<Detection2D> projected;
  for (int j = 0; j < out.num_keypoints(); ++j) {
    std::vector<Eigen::Vector3d> origins, directions;
    for (size_t k = 0; k < rig.size(); ++k) {
      const Detection2D& d = out.at(t_prev, static_cast<int>(k), j);
      if (d.IsMissing() || d.confidence < min_confidence) continue;
      origins.push_back(rig[k].CenterInWorld());
      directions.push_back(rig[k].UnprojectToWorld({d.u, d.v}));
    }
    Eigen::Vector3d x;
    if (!NearestPointToRays(origins, directions, &x) || !rig[c].InFront(x)) continue;
    const Eigen::Vector2d px = rig[c].Project(x);
    if (px.allFinite()) projected.push_back({px.x(), px.y(), 1.0});
  }
  return Extent(projected, 0, box);
}

// Per camera: where its boxes came from and what became of them.
struct CameraCounts {
  int from_box = 0, reprojected = 0, tracked = 0, no_box = 0, clamped = 0, outside = 0;
  int ended_at = -1;  // a video shorter than an estimated frame count ends here
};

// The box of camera c at frame t (before dilation): the box detector's
// keypoints, else the previous frame's 3D estimate reprojected, else the
// previous frame's own keypoints; counted in `n`. The last two first run the
// crops waiting in `batch`, since they need the previous frame's detections.
bool FindBox(const OnnxDetectorOptions& o, const Observations2D& boxes,
             const std::vector<int>& box_index, const Rig& rig, const Observations2D& out, int t,
             size_t c, CropBatch* batch, CameraCounts* n, Box* box) {
  std::vector<Detection2D> points;
  if (t < boxes.num_frames())
    for (int j : box_index) points.push_back(boxes.at(t, static_cast<int>(c), j));
  if (Extent(points, o.box_min_confidence, box)) {
    ++n->from_box;
    return true;
  }
  if (o.box_reproject && t > 0) {
    batch->Run();
    if (ReprojectedBox(rig, out, t - 1, c, o.box_min_confidence, box)) {
      ++n->reprojected;
      return true;
    }
  }
  if (o.box_track && t > 0) {
    batch->Run();
    std::vector<Detection2D> own;
    for (int j = 0; j < out.num_keypoints(); ++j)
      own.push_back(out.at(t - 1, static_cast<int>(c), j));
    if (Extent(own, o.box_min_confidence, box)) {
      ++n->tracked;
      return true;
    }
  }
  ++n->no_box;
  return false;
}


// The network input of camera `camera`'s frame t in `box`: dilated, clamped
// to the image (counted in `n`; a box entirely outside it is skipped or an
// error, as box_outside says), MMPose's crop, channel order and
// normalisation. False when skipped.
bool CropOf(const OnnxDetectorOptions& o, Box box, const cv::Mat& frame, const std::string& camera,
            const std::string& video, int t, CameraCounts* n, CropBatch::Crop* p) {
  const int W = o.input_width, H = o.input_height;
  box.x0 -= o.box_dilation_px;
  box.y0 -= o.box_dilation_px;
  box.x1 += o.box_dilation_px;
  box.y1 += o.box_dilation_px;
  // Clamp to the image (pixel centres 0..size-1); nothing left: outside.
  const Box raw = box;
  const int img_w = frame.cols, img_h = frame.rows;
  box.x0 = std::max(box.x0, 0.0);
  box.y0 = std::max(box.y0, 0.0);
  box.x1 = std::min(box.x1, img_w - 1.0);
  box.y1 = std::min(box.y1, img_h - 1.0);
  if (box.x0 > box.x1 || box.y0 > box.y1) {
    if (o.box_outside == "error")
      HB_THROW("onnx: camera '", camera, "': ", video, " frame ", t, ": the box [",
               FormatDouble(raw.x0), ", ", FormatDouble(raw.y0), "]..[", FormatDouble(raw.x1), ", ",
               FormatDouble(raw.y1), "] px lies outside the ", img_w, "x", img_h,
               " image (box_outside: skip leaves such frames missing)");
    ++n->outside;
    return false;
  }
  if (box.x0 != raw.x0 || box.y0 != raw.y0 || box.x1 != raw.x1 || box.y1 != raw.y1) ++n->clamped;
  p->video = &video;
  p->crop = MakeCrop(box.x0, box.y0, box.x1, box.y1, o.box_padding, W, H);
  const cv::Matx23d m(p->crop.scale, 0, 0.5 * W - p->crop.scale * p->crop.centre_x, 0,
                      p->crop.scale, 0.5 * H - p->crop.scale * p->crop.centre_y);
  cv::Mat crop;
  cv::warpAffine(frame, crop, m, cv::Size(W, H), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                 cv::Scalar(0, 0, 0));
  if (o.bgr_to_rgb) cv::cvtColor(crop, crop, cv::COLOR_BGR2RGB);
  crop.convertTo(p->input, CV_32FC3);
  cv::subtract(p->input, cv::Scalar(o.mean[0], o.mean[1], o.mean[2]), p->input);
  cv::divide(p->input, cv::Scalar(o.stdev[0], o.stdev[1], o.stdev[2]), p->input);
  return true;
}

// Stages of OnnxDetector::DetectWithNotes.

// For each keypoint of `set`, its index among the model's keypoints (-1:
// the model lacks it); an error when the model has none of them.
std::vector<int> ModelIndices(const KeypointSet& set, const std::vector<std::string>& model_names) {
  std::vector<int> from_model(set.size(), -1);
  int mapped = 0;
  for (int j = 0; j < set.size(); ++j) {
    const auto it = std::find(model_names.begin(), model_names.end(), set.Name(j));
    if (it != model_names.end()) {
      from_model[j] = static_cast<int>(it - model_names.begin());
      ++mapped;
    }
  }
  if (mapped == 0)
    HB_THROW("onnx: no keypoint of set '", set.name(), "' is a model keypoint (",
             Join(model_names, ", "), ")");
  return from_model;
}

// The box detector's detections on the trial's frames, its notes into
// *box_notes and into *box_index the box keypoints whose extent is the box.
Observations2D BoxDetections(const OnnxDetectorOptions& o, const DetectorInput& input,
                             std::vector<std::string>* box_notes, std::vector<int>* box_index) {
  const KeypointSet box_set = BoxKeypointSet(o);
  DetectorInput box_input = input;
  box_input.keypoints = &box_set;
  box_input.ground_truth = nullptr;
  // The box detections may cover fewer frames than the trial (the frames
  // after them have no box, or a tracked one).
  box_input.num_frames = 0;
  const Observations2D boxes =
      PrecomputedDetector(BoxOptions(o)).DetectWithNotes(box_input, box_notes);
  for (const std::string& k : o.box_keypoints) box_index->push_back(box_set.IndexOf(k));
  if (box_index->empty())
    for (int j = 0; j < box_set.size(); ++j) box_index->push_back(j);
  return boxes;
}

// One frame source per camera's video; errors name the camera.
std::vector<std::unique_ptr<FrameSource>> OpenFrameSources(const DetectorInput& input) {
  const Rig& rig = *input.rig;
  std::vector<std::unique_ptr<FrameSource>> sources(rig.size());
  for (size_t c = 0; c < rig.size(); ++c) {
    try {
      sources[c] = FrameSource::Open(input.video_paths[c]);
    } catch (const Error& e) {
      HB_THROW("onnx: camera '", rig[c].name(), "': ", e.what());
    }
  }
  return sources;
}

// Frame t of every camera's video into (*frames)[c]; a video that ends is
// recorded in (*counts)[c].ended_at, or is an error when the trial's frame
// count T is known.
void ReadFrames(const DetectorInput& input, int t, int T,
                std::vector<std::unique_ptr<FrameSource>>* sources, std::vector<cv::Mat>* frames,
                std::vector<CameraCounts>* counts) {
  const Rig& rig = *input.rig;
  for (size_t c = 0; c < rig.size(); ++c) {
    if ((*counts)[c].ended_at >= 0 || (*sources)[c]->Next(&(*frames)[c])) continue;
    // A recording's frame count is the longest video's as its container
    // reports it: a camera that stopped earlier has empty frames after its
    // end (said in the notes). A known count (synthetic trials) must be met.
    if (!input.num_frames_estimated)
      HB_THROW("onnx: camera '", rig[c].name(), "': ", input.video_paths[c], " ends after ", t,
               " frames, but the trial has ", T, " (frame ", t, " cannot be read)");
    (*counts)[c].ended_at = t;
  }
}

// Per camera, where its boxes came from and what became of them, for the notes.
std::vector<std::string> CameraNotes(const DetectorInput& input,
                                     const std::vector<CameraCounts>& counts, int T) {
  const Rig& rig = *input.rig;
  std::vector<std::string> camera_notes;
  for (size_t c = 0; c < rig.size(); ++c) {
    const CameraCounts& n = counts[c];
    camera_notes.push_back(StrCat(
        rig[c].name(), ": ", n.from_box, " from the box detector, ", n.reprojected,
        " reprojected, ", n.tracked, " tracked, ", n.no_box, " without a box, ", n.clamped,
        " clamped to the image, ", n.outside, " outside it",
        n.ended_at >= 0
            ? StrCat("; ", input.video_paths[c], " ends after ", n.ended_at,
                     " frames of the trial's ", T, " (the longest video's count): frames ",
                     n.ended_at, "..", T - 1, " are empty")
            : std::string()));
  }
  return camera_notes;
}

}  // namespace

Observations2D OnnxDetector::DetectWithNotes(const DetectorInput& input,
                                             std::vector<std::string>* notes) const {
  const OnnxDetectorOptions& o = options_;
  if (!input.rig || input.rig->empty()) HB_THROW("onnx: the trial has no rig");
  if (!input.keypoints) HB_THROW("onnx: the trial has no keypoint set");
  const Rig& rig = *input.rig;
  const size_t C = rig.size();
  if (input.video_paths.size() != C)
    HB_THROW("onnx: trial '", input.trial_id, "' has ", input.video_paths.size(),
             " videos for ", C, " cameras (the onnx detector reads the frames: set data.videos)");
  const std::string model_path = ResolveModel(o.model, input.config_dir);
  Network network = LoadNetwork(o, model_path);
  const std::vector<std::string> model_names = ModelKeypoints(o);
  const int K = static_cast<int>(model_names.size());
  const KeypointSet& set = *input.keypoints;
  const std::vector<int> from_model = ModelIndices(set, model_names);

  std::vector<std::string> box_notes;
  std::vector<int> box_index;
  const Observations2D boxes = BoxDetections(o, input, &box_notes, &box_index);
  const int T = input.num_frames > 0 ? input.num_frames : boxes.num_frames();

  Observations2D out(T, static_cast<int>(C), set, input.fps_hz);
  const bool tty = o.progress && isatty(fileno(stderr));

  std::vector<std::unique_ptr<FrameSource>> sources = OpenFrameSources(input);
  std::vector<CameraCounts> counts(C);
  CropBatch batch(o, &network, model_path, from_model, K, &out);
  std::vector<cv::Mat> frames(C);
  // Frame by frame over the cameras: a box reprojected from the previous
  // frame needs every camera's detections of that frame.
  for (int t = 0; t < T; ++t) {
    ReadFrames(input, t, T, &sources, &frames, &counts);
    if (tty && (t % 10 == 0 || t + 1 == T)) {
      std::fprintf(stderr, "\ronnx: frame %d/%d (%zu cameras) ", t + 1, T, C);
      std::fflush(stderr);
    }
    for (size_t c = 0; c < C; ++c) {
      CameraCounts& n = counts[c];
      if (n.ended_at >= 0) continue;
      Box box;
      if (!FindBox(o, boxes, box_index, rig, out, t, c, &batch, &n, &box)) continue;
      CropBatch::Crop p;
      if (!CropOf(o, box, frames[c], rig[c].name(), input.video_paths[c], t, &n, &p)) continue;
      p.t = t;
      p.c = static_cast<int>(c);
      batch.Add(std::move(p));
    }
  }
  batch.Run();
  if (tty) std::fprintf(stderr, "\n");
  if (notes) {
    notes->clear();
    notes->push_back(StrCat("onnx: ", model_path, " (", network.simcc ? "simcc" : "heatmap",
                            ", input ", o.input_width, "x", o.input_height, "), ", T,
                            " frames; crops per camera: ",
                            Join(CameraNotes(input, counts, T), "; ")));
    for (const std::string& n : box_notes) notes->push_back("box detector: " + n);
  }
  return out;
}

void RegisterOnnxDetector(DetectorRegistry* registry) {
  RegisterPlugin<OnnxDetector, OnnxDetectorOptions>(
      registry, "onnx",
      "top-down keypoint network (RTMPose SimCC, HRNet heatmaps) in ONNX on box crops of the "
      "videos, OpenCV dnn (docs/detectors.md)");
}

}  // namespace hb
