#include "methods/mlp_trajectory.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/random.h"
#include "methods/reprojection_objective.h"

namespace hb {

namespace {

// Bounds of the scales (projected after every step): a subject is neither
// half nor twice the model, and Evaluate needs scales > 0.
constexpr double kMinScale = 0.5;
constexpr double kMaxScale = 2.0;
// Floors of the output spread of unlimited coordinates (root pose): a root
// that stands still in the init still gets a useful range.
constexpr double kMinSpreadM = 0.05;
constexpr double kMinSpreadRad = 0.1;
// Unit of translations in the pretraining loss: 0.1 m counts as 1 rad.
constexpr double kPretrainUnitM = 0.1;

double Sigmoid(double y) {
  // Two branches keep exp's argument non-positive (no overflow).
  if (y >= 0) {
    const double e = std::exp(-y);
    return 1 / (1 + e);
  }
  const double e = std::exp(y);
  return e / (1 + e);
}

// The network of checked options (Check() before the Mlp constructor's
// invariant checks, so bad widths are an hb::Error, not an abort).
Mlp CheckedMlp(const MlpTrajectoryOptions& options, int num_coordinates) {
  options.Check();
  return Mlp(2 * options.encoding_frequencies, options.hidden_widths, std::max(1, num_coordinates));
}

// Stages of the MlpTrajectoryProblem constructor.

// The inputs' sizes and values, checked against the model and the rig.
void CheckProblemInputs(const Observations2D& observations, const Rig& rig,
                        const KinematicModel& model, const ModelFit& init,
                        const ReprojectionObjectiveOptions& objective) {
  const int T = observations.num_frames();
  const int Q = model.num_coordinates();
  const int G = model.num_scales();
  const int M = model.num_markers();
  if (T < 2) HB_THROW("MLP trajectory: needs at least 2 frames, got ", T);
  if (Q < 1) HB_THROW("MLP trajectory: model '", model.name(), "' has no coordinates");
  if (observations.num_cameras() != static_cast<int>(rig.size()))
    HB_THROW("MLP trajectory: the observations have ", observations.num_cameras(),
             " cameras, the rig has ", rig.size());
  if (init.coordinates.rows() != T || init.coordinates.cols() != Q)
    HB_THROW("MLP trajectory: init has ", init.coordinates.rows(), " x ", init.coordinates.cols(),
             " coordinates, expected ", T, " frames x ", Q, " coordinates of model '", model.name(),
             "'");
  if (init.scales.size() != G)
    HB_THROW("MLP trajectory: init has ", init.scales.size(), " scales, model '", model.name(),
             "' has ", G, " scale groups");
  if (init.offsets.rows() != M)
    HB_THROW("MLP trajectory: init has ", init.offsets.rows(), " marker offsets, model '",
             model.name(), "' has ", M, " markers");
  if (static_cast<int>(init.frame_status.size()) != T)
    HB_THROW("MLP trajectory: init has ", init.frame_status.size(), " frame statuses for ", T,
             " frames");
  if (!init.scales.allFinite() || !init.offsets.allFinite())
    HB_THROW("MLP trajectory: init scales or offsets are not finite");
  objective.Check();
}

// The output map of coordinate i: its range, the init's mean and spread over
// the usable frames (row i of `target` [Q x T], `usable` of them flagged), the
// unit of its pretraining loss and the output bias that starts it at the mean.
struct CoordinateOutput {
  double lower, upper, mean, spread, target_unit, bias;
  bool bounded;
};

CoordinateOutput OutputOfCoordinate(const Coordinate& c, const Eigen::MatrixXd& target, int i,
                                    const std::vector<bool>& target_usable, int usable) {
  CoordinateOutput out;
  double sum = 0, sum2 = 0;
  for (int t = 0; t < static_cast<int>(target.cols()); ++t)
    if (target_usable[t]) {
      sum += target(i, t);
      sum2 += target(i, t) * target(i, t);
    }
  const double mean = sum / usable;
  const double stddev = std::sqrt(std::max(0.0, sum2 / usable - mean * mean));
  const bool metres = c.unit == CoordinateUnit::kMetre;
  out.target_unit = metres ? kPretrainUnitM : 1.0;
  out.lower = c.lower;
  out.upper = c.upper;
  out.mean = mean;
  out.spread = std::max(stddev, metres ? kMinSpreadM : kMinSpreadRad);
  out.bounded = c.limited && std::isfinite(c.lower) && std::isfinite(c.upper) && c.upper > c.lower;
  if (out.bounded) {
    const double u = std::clamp((mean - c.lower) / (c.upper - c.lower), 0.01, 0.99);
    out.bias = std::log(u / (1 - u));
  } else {
    out.bias = 0;
  }
  return out;
}

// Per frame: valid when it has a usable detection of a keypoint with a
// marker, else interpolated by the network.
std::vector<PointStatus> ObservedFrameStatus(const Observations2D& observations,
                                             const std::vector<int>& keypoint_marker,
                                             const ReprojectionObjectiveOptions& objective) {
  const int T = observations.num_frames();
  std::vector<PointStatus> frame_status(T, PointStatus::kInterpolated);
  for (int t = 0; t < T; ++t)
    for (int c = 0; c < observations.num_cameras() && frame_status[t] != PointStatus::kValid; ++c)
      for (int j = 0; j < observations.num_keypoints(); ++j) {
        const Detection2D& d = observations.at(t, c, j);
        if (keypoint_marker[j] >= 0 && UsesDetection(d, objective)) {
          frame_status[t] = PointStatus::kValid;
          break;
        }
      }
  return frame_status;
}

}  // namespace

const OptionFields<MlpTrajectoryOptions>& MlpTrajectoryOptions::Fields() {
  using O = MlpTrajectoryOptions;
  static const auto* f =
      &(*new OptionFields<O>("MlpTrajectoryOptions"))
           .Add("hidden_widths", &O::hidden_widths, "", "hidden layer widths", Rule::AtLeast(1))
           .Add("encoding_frequencies", &O::encoding_frequencies, "",
                "sinusoid frequencies of the positional encoding", Rule::Range(1, 64))
           .Add("iterations", &O::iterations, "", "AdamW iterations", Rule::AtLeast(1))
           .Add("learning_rate_initial", &O::learning_rate_initial, "",
                "learning rate at the first iteration", Rule::Positive())
           .Add("learning_rate_final", &O::learning_rate_final, "",
                "learning rate at the last iteration (exponential decay)", Rule::Positive())
           .Add("beta1", &O::beta1, "", "AdamW first-moment decay", Rule::Range(0, 1, false, true))
           .Add("beta2", &O::beta2, "", "AdamW second-moment decay", Rule::Range(0, 1, false, true))
           .Add("epsilon", &O::epsilon, "", "AdamW denominator epsilon", Rule::Positive())
           .Add("weight_decay", &O::weight_decay, "",
                "AdamW decoupled weight decay (network weights only)", Rule::NonNegative())
           .Add("pretrain_iterations", &O::pretrain_iterations, "",
                "supervised iterations on the initial trajectory first", Rule::NonNegative());
  return *f;
}

void MlpTrajectoryOptions::Check() const { Fields().Check(*this); }

MlpTrajectoryOptions MlpTrajectoryOptions::PaperPreset() {
  MlpTrajectoryOptions o;
  o.hidden_widths = {128, 256, 512, 1024, 2048, 2048, 4096};
  o.encoding_frequencies = 17;
  o.iterations = 40000;
  o.learning_rate_initial = 1e-4;
  o.learning_rate_final = 1e-7;
  o.beta1 = 0.8;
  o.weight_decay = 1e-5;
  return o;
}

Eigen::VectorXd PrescaledTime(const std::vector<double>& timestamps_s) {
  const int n = static_cast<int>(timestamps_s.size());
  if (n < 2) HB_THROW("MLP trajectory: needs at least 2 frames, got ", n);
  const double t0 = timestamps_s.front();
  const double span = timestamps_s.back() - t0;
  if (!(span > 0) || !std::isfinite(span))
    HB_THROW("MLP trajectory: timestamps must increase, got first ", t0, " s and last ",
             timestamps_s.back(), " s");
  Eigen::VectorXd tau(n);
  for (int i = 0; i < n; ++i) tau[i] = M_PI * (timestamps_s[i] - t0) / span;
  return tau;
}

Eigen::VectorXd EncodingFrequencies(int num_frequencies, int num_frames) {
  HB_CHECK(num_frequencies >= 1);
  Eigen::VectorXd w(num_frequencies);
  const double w_max = std::max(1.0, (num_frames - 1) / 2.0);
  for (int k = 0; k < num_frequencies; ++k)
    w[k] = num_frequencies == 1 ? 1.0 : std::pow(w_max, static_cast<double>(k) / (num_frequencies - 1));
  return w;
}

Eigen::MatrixXd PositionalEncoding(const Eigen::VectorXd& tau, const Eigen::VectorXd& frequencies) {
  const int L = static_cast<int>(frequencies.size());
  Eigen::MatrixXd e(2 * L, tau.size());
  for (int t = 0; t < tau.size(); ++t)
    for (int k = 0; k < L; ++k) {
      e(2 * k, t) = std::sin(frequencies[k] * tau[t]);
      e(2 * k + 1, t) = std::cos(frequencies[k] * tau[t]);
    }
  return e;
}

double LearningRate(double initial, double final_rate, int iteration, int num_iterations) {
  if (num_iterations <= 1) return initial;
  const double fraction = static_cast<double>(iteration) / (num_iterations - 1);
  return initial * std::pow(final_rate / initial, fraction);
}

void AdamWStep(const Eigen::VectorXd& gradient, const Eigen::VectorXd& decay_mask, double lr,
               const MlpTrajectoryOptions& options, AdamWState* state, Eigen::VectorXd* x) {
  HB_CHECK(gradient.size() == x->size() && decay_mask.size() == x->size());
  if (state->m.size() != x->size()) {
    state->m = Eigen::VectorXd::Zero(x->size());
    state->v = Eigen::VectorXd::Zero(x->size());
    state->step = 0;
  }
  ++state->step;
  const double b1 = options.beta1, b2 = options.beta2;
  const double c1 = 1 - std::pow(b1, state->step);
  const double c2 = 1 - std::pow(b2, state->step);
  state->m = b1 * state->m + (1 - b1) * gradient;
  state->v = b2 * state->v + (1 - b2) * gradient.cwiseProduct(gradient);
  const double wd = options.weight_decay;
  const double eps = options.epsilon;
  // One vectorised pass (Eigen array expression): at the paper's size this
  // update of 15.5 M parameters is a visible part of an iteration.
  x->array() -= lr * ((state->m.array() / c1) / ((state->v.array() / c2).sqrt() + eps) +
                      decay_mask.array() * wd * x->array());
}

// ---- Mlp ----

Mlp::Mlp(int num_inputs, const std::vector<int>& hidden_widths, int num_outputs) {
  HB_CHECK(num_inputs > 0 && num_outputs > 0);
  widths_.push_back(num_inputs);
  for (int w : hidden_widths) {
    HB_CHECK(w > 0);
    widths_.push_back(w);
  }
  widths_.push_back(num_outputs);
  int offset = 0;
  for (int l = 0; l + 1 < static_cast<int>(widths_.size()); ++l) {
    weight_offsets_.push_back(offset);
    offset += widths_[l + 1] * widths_[l] + widths_[l + 1];
  }
  num_parameters_ = offset;
}

Eigen::VectorXd Mlp::Initialize(const Eigen::VectorXd& output_bias, uint64_t seed) const {
  HB_CHECK(output_bias.size() == num_outputs());
  Eigen::VectorXd p = Eigen::VectorXd::Zero(num_parameters_);
  Rng rng(seed);
  for (int l = 0; l < num_layers(); ++l) {
    const bool last = l + 1 == num_layers();
    const double stddev =
        last ? 0.1 / std::sqrt(static_cast<double>(widths_[l])) : std::sqrt(2.0 / widths_[l]);
    const int n = widths_[l + 1] * widths_[l];
    for (int i = 0; i < n; ++i) p[weight_offset(l) + i] = stddev * rng.Normal();
    if (last) p.segment(bias_offset(l), widths_[l + 1]) = output_bias;
  }
  return p;
}

const Eigen::MatrixXd& Mlp::Forward(const Eigen::Ref<const Eigen::VectorXd>& parameters,
                                    const Eigen::MatrixXd& inputs) {
  HB_CHECK(parameters.size() == num_parameters_ && inputs.rows() == num_inputs());
  const int L = num_layers();
  activations_.resize(L);
  activations_[0] = inputs;
  for (int l = 0; l < L; ++l) {
    const Eigen::Map<const Eigen::MatrixXd> W(parameters.data() + weight_offset(l), widths_[l + 1],
                                              widths_[l]);
    const Eigen::Map<const Eigen::VectorXd> b(parameters.data() + bias_offset(l), widths_[l + 1]);
    Eigen::MatrixXd& out = l + 1 < L ? activations_[l + 1] : output_;
    out.resize(widths_[l + 1], inputs.cols());
    out.noalias() = W * activations_[l];
    out.colwise() += b;
    if (l + 1 < L) out = out.cwiseMax(0.0);
  }
  return output_;
}

void Mlp::Backward(const Eigen::Ref<const Eigen::VectorXd>& parameters,
                   const Eigen::MatrixXd& doutputs, Eigen::VectorXd* gradient) {
  const int L = num_layers();
  HB_CHECK(static_cast<int>(activations_.size()) == L && doutputs.rows() == num_outputs() &&
           doutputs.cols() == activations_[0].cols() && gradient->size() >= num_parameters_);
  delta_ = doutputs;
  for (int l = L - 1; l >= 0; --l) {
    const Eigen::Map<const Eigen::MatrixXd> W(parameters.data() + weight_offset(l), widths_[l + 1],
                                              widths_[l]);
    Eigen::Map<Eigen::MatrixXd> dW(gradient->data() + weight_offset(l), widths_[l + 1], widths_[l]);
    Eigen::Map<Eigen::VectorXd> db(gradient->data() + bias_offset(l), widths_[l + 1]);
    dW.noalias() += delta_ * activations_[l].transpose();
    db += delta_.rowwise().sum();
    if (l > 0) {
      delta_next_.resize(widths_[l], delta_.cols());
      delta_next_.noalias() = W.transpose() * delta_;
      // ReLU: the derivative is 1 where the stored (post-ReLU) activation is > 0.
      delta_next_ = (activations_[l].array() > 0).select(delta_next_, 0.0);
      std::swap(delta_, delta_next_);
    }
  }
}

// ---- MlpTrajectoryProblem ----

MlpTrajectoryProblem::MlpTrajectoryProblem(const Observations2D& observations, const Rig& rig,
                                           const KinematicModel& model, const ModelFit& init,
                                           const ReprojectionObjectiveOptions& objective,
                                           const MlpTrajectoryOptions& options, uint64_t seed)
    : observations_(observations),
      rig_(rig),
      model_(model),
      objective_(objective),
      options_(options),
      num_frames_(observations.num_frames()),
      mlp_(CheckedMlp(options, model.num_coordinates())) {
  const int T = num_frames_;
  const int Q = model.num_coordinates();
  const int G = model.num_scales();
  const int M = model.num_markers();
  CheckProblemInputs(observations, rig, model, init, objective_);

  encoding_ = PositionalEncoding(PrescaledTime(observations.timestamps_s()),
                                 EncodingFrequencies(options.encoding_frequencies, T));

  // Pretraining target: the usable rows of init.
  target_ = init.coordinates.transpose();
  target_usable_.assign(T, false);
  int usable = 0;
  for (int t = 0; t < T; ++t) {
    target_usable_[t] =
        init.frame_status[t] != PointStatus::kFailed && init.coordinates.row(t).allFinite();
    usable += target_usable_[t];
  }
  if (usable == 0) HB_THROW("MLP trajectory: init has no usable frame (all failed or NaN)");

  // Output map per coordinate, centred on the init's mean.
  bounded_.assign(Q, false);
  held_.assign(Q, false);
  neutral_ = model.NeutralCoordinates();
  for (int c : init.observability.UnobservedCoordinates()) held_[c] = true;
  held_scales_ = init.observability.UnobservedScales();
  lower_.resize(Q);
  upper_.resize(Q);
  mean_.resize(Q);
  spread_.resize(Q);
  target_unit_.resize(Q);
  Eigen::VectorXd output_bias(Q);
  for (int i = 0; i < Q; ++i) {
    const CoordinateOutput out =
        OutputOfCoordinate(model.coordinates()[i], target_, i, target_usable_, usable);
    target_unit_[i] = out.target_unit;
    lower_[i] = out.lower;
    upper_[i] = out.upper;
    mean_[i] = out.mean;
    spread_[i] = out.spread;
    bounded_[i] = out.bounded;
    output_bias[i] = out.bias;
  }

  const int P = mlp_.num_parameters();
  x_.resize(P + G + 3 * M);
  x_.head(P) = mlp_.Initialize(output_bias, seed);
  x_.segment(P, G) = init.scales;
  for (int m = 0; m < M; ++m) x_.segment<3>(P + G + 3 * m) = init.offsets.row(m).transpose();
  ProjectScales();
  decay_mask_ = Eigen::VectorXd::Zero(x_.size());
  decay_mask_.head(P).setOnes();

  keypoint_marker_ = MarkerIndexForKeypoints(model, observations.keypoints());
  int keypoints_with_marker = 0;
  for (int m : keypoint_marker_) keypoints_with_marker += m >= 0;
  if (keypoints_with_marker == 0)
    HB_THROW("MLP trajectory: no keypoint of the observations has a marker in model '",
             model.name(), "'");
  frame_status_ = ObservedFrameStatus(observations, keypoint_marker_, objective_);
  normalisation_ = 1.0 / (static_cast<double>(T) * keypoints_with_marker * rig.size());
}

void MlpTrajectoryProblem::set_parameters(const Eigen::VectorXd& x) {
  HB_CHECK(x.size() == x_.size());
  x_ = x;
}

void MlpTrajectoryProblem::ProjectScales() {
  const int P = mlp_.num_parameters();
  for (int g = 0; g < model_.num_scales(); ++g)
    x_[P + g] = std::clamp(x_[P + g], kMinScale, kMaxScale);
  for (int g : held_scales_) x_[P + g] = 1;
}

void MlpTrajectoryProblem::MapOutputs(const Eigen::MatrixXd& y, Eigen::MatrixXd* q,
                                      Eigen::MatrixXd* dq_dy) const {
  const int Q = static_cast<int>(y.rows());
  q->resize(Q, y.cols());
  if (dq_dy) dq_dy->resize(Q, y.cols());
  for (int t = 0; t < y.cols(); ++t)
    for (int i = 0; i < Q; ++i) {
      if (held_[i]) {
        (*q)(i, t) = neutral_[i];
        if (dq_dy) (*dq_dy)(i, t) = 0;
      } else if (bounded_[i]) {
        const double s = Sigmoid(y(i, t));
        const double range = upper_[i] - lower_[i];
        // Keep q strictly inside the limits even where the sigmoid rounds to 0 or 1.
        (*q)(i, t) = std::clamp(lower_[i] + range * s, lower_[i], upper_[i]);
        if (dq_dy) (*dq_dy)(i, t) = range * s * (1 - s);
      } else {
        (*q)(i, t) = mean_[i] + spread_[i] * y(i, t);
        if (dq_dy) (*dq_dy)(i, t) = spread_[i];
      }
    }
}

CoordinateTrajectory MlpTrajectoryProblem::Coordinates() {
  const Eigen::MatrixXd& y = mlp_.Forward(x_.head(mlp_.num_parameters()), encoding_);
  Eigen::MatrixXd q;
  MapOutputs(y, &q, nullptr);
  return q.transpose();
}

ModelFit MlpTrajectoryProblem::Fit() {
  ModelFit fit;
  fit.coordinates = Coordinates();
  const int P = mlp_.num_parameters();
  const int G = model_.num_scales();
  const int M = model_.num_markers();
  fit.scales = x_.segment(P, G);
  fit.offsets.resize(M, 3);
  for (int m = 0; m < M; ++m) fit.offsets.row(m) = x_.segment<3>(P + G + 3 * m).transpose();
  fit.frame_status = frame_status_;
  return fit;
}

double MlpTrajectoryProblem::Objective(Eigen::VectorXd* gradient) {
  const int P = mlp_.num_parameters();
  const int Q = model_.num_coordinates();
  const int G = model_.num_scales();
  const int M = model_.num_markers();
  const int T = num_frames_;
  const int C = observations_.num_cameras();
  const int J = observations_.num_keypoints();
  const Eigen::Ref<const Eigen::VectorXd> network = x_.head(P);
  const Eigen::MatrixXd& y = mlp_.Forward(network, encoding_);
  Eigen::MatrixXd q, dq_dy;
  MapOutputs(y, &q, gradient ? &dq_dy : nullptr);
  const Eigen::VectorXd scales = x_.segment(P, G);
  MarkerPoints offsets(M, 3);
  for (int m = 0; m < M; ++m) offsets.row(m) = x_.segment<3>(P + G + 3 * m).transpose();

  Eigen::MatrixXd dq;  // [Q x T] d (sum of weighted Huber terms) / d q
  Eigen::VectorXd dscales = Eigen::VectorXd::Zero(G);
  MarkerPoints doffsets = MarkerPoints::Zero(M, 3);
  if (gradient) dq = Eigen::MatrixXd::Zero(Q, T);
  MarkerPoints dmarkers(M, 3);
  std::vector<bool> marker_used(M);
  Eigen::Matrix<double, 2, 3> dpixel_dpoint;
  double sum = 0;
  const double delta = objective_.huber_px;
  for (int t = 0; t < T; ++t) {
    if (frame_status_[t] != PointStatus::kValid) continue;  // no detections: no terms
    const Eigen::VectorXd qt = q.col(t);
    model_.Evaluate(qt, scales, offsets, gradient != nullptr, &kinematics_);
    dmarkers.setZero();
    std::fill(marker_used.begin(), marker_used.end(), false);
    for (int c = 0; c < C; ++c) {
      const Camera& camera = rig_[c];
      for (int j = 0; j < J; ++j) {
        const int m = keypoint_marker_[j];
        if (m < 0) continue;
        const Detection2D& d = observations_.at(t, c, j);
        if (!UsesDetection(d, objective_)) continue;
        const Eigen::Vector3d x = kinematics_.markers.row(m).transpose();
        // As EvaluateReprojectionObjective: a marker behind the camera (or an
        // unprojectable one) contributes nothing.
        const Eigen::Vector3d x_in_cam = camera.cam_from_world() * x;
        if (!(x_in_cam.z() > 0)) continue;
        const Eigen::Vector2d pixel =
            camera.ProjectFromCamera(x_in_cam, gradient ? &dpixel_dpoint : nullptr);
        if (!pixel.allFinite()) continue;
        const Eigen::Vector2d r(pixel[0] - d.u, pixel[1] - d.v);
        const double e = r.norm();
        // Huber g(e): quadratic to delta, then linear; dg/dr = r or delta r / e.
        Eigen::Vector2d dg;
        if (e <= delta) {
          sum += d.confidence * 0.5 * e * e;
          dg = d.confidence * r;
        } else {
          sum += d.confidence * delta * (e - 0.5 * delta);
          dg = (d.confidence * delta / e) * r;
        }
        if (gradient) {
          // d pixel / d x = (d pixel / d x_in_cam) R_cam_from_world.
          dmarkers.row(m) +=
              (camera.cam_from_world().R().transpose() * (dpixel_dpoint.transpose() * dg))
                  .transpose();
          marker_used[m] = true;
        }
      }
    }
    if (!gradient) continue;
    // Chain through the kinematics: only the marker's own coordinate columns are non-zero.
    for (int m = 0; m < M; ++m) {
      if (!marker_used[m]) continue;
      const Eigen::Vector3d g = dmarkers.row(m).transpose();
      for (int k : model_.markers()[m].coordinates)
        dq(k, t) += kinematics_.dmarkers_dcoordinates.block<3, 1>(3 * m, k).dot(g);
      dscales += kinematics_.dmarkers_dscales.middleRows<3>(3 * m).transpose() * g;
      doffsets.row(m) += (kinematics_.dmarker_doffset[m].transpose() * g).transpose();
    }
  }
  const double reprojection = normalisation_ * sum;
  const double offset_term = offsets.squaredNorm() / (3.0 * M);
  const double total = reprojection + objective_.offset_weight * offset_term;
  if (gradient) {
    gradient->setZero(x_.size());
    const Eigen::MatrixXd dy = (normalisation_ * dq).cwiseProduct(dq_dy);
    mlp_.Backward(network, dy, gradient);
    gradient->segment(P, G) = normalisation_ * dscales;
    const double offset_scale = objective_.offset_weight * 2.0 / (3.0 * M);
    for (int m = 0; m < M; ++m)
      gradient->segment<3>(P + G + 3 * m) =
          (normalisation_ * doffsets.row(m) + offset_scale * offsets.row(m)).transpose();
  }
  return total;
}

double MlpTrajectoryProblem::PretrainLoss(Eigen::VectorXd* gradient) {
  const int P = mlp_.num_parameters();
  const int Q = model_.num_coordinates();
  const int T = num_frames_;
  const Eigen::Ref<const Eigen::VectorXd> network = x_.head(P);
  const Eigen::MatrixXd& y = mlp_.Forward(network, encoding_);
  Eigen::MatrixXd q, dq_dy;
  MapOutputs(y, &q, gradient ? &dq_dy : nullptr);
  int usable = 0;
  for (int t = 0; t < T; ++t) usable += target_usable_[t];
  const double norm = 1.0 / (static_cast<double>(usable) * Q);
  double loss = 0;
  Eigen::MatrixXd dy;
  if (gradient) dy = Eigen::MatrixXd::Zero(Q, T);
  for (int t = 0; t < T; ++t) {
    if (!target_usable_[t]) continue;
    for (int i = 0; i < Q; ++i) {
      const double r = (q(i, t) - target_(i, t)) / target_unit_[i];
      loss += norm * r * r;
      if (gradient) dy(i, t) = norm * 2 * r / target_unit_[i] * dq_dy(i, t);
    }
  }
  if (gradient) {
    gradient->setZero(x_.size());
    mlp_.Backward(network, dy, gradient);
  }
  return loss;
}

double MlpTrajectoryProblem::Optimize(bool pretrain, int iterations) {
  AdamWState state;
  Eigen::VectorXd gradient(x_.size());
  double first = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < iterations; ++k) {
    const double loss = pretrain ? PretrainLoss(&gradient) : Objective(&gradient);
    if (k == 0) first = loss;
    ReportProgress(progress_, pretrain ? "mlp: pretraining" : "mlp: AdamW", k, iterations, loss);
    if (!std::isfinite(loss) || !gradient.allFinite())
      HB_THROW("MLP trajectory: ", pretrain ? "pretraining loss" : "objective",
               " became non-finite at iteration ", k, " (learning rate too high?)");
    const double lr =
        LearningRate(options_.learning_rate_initial, options_.learning_rate_final, k, iterations);
    AdamWStep(gradient, decay_mask_, lr, options_, &state, &x_);
    if (!pretrain) ProjectScales();
  }
  return first;
}

ModelFit FitMlpTrajectory(const Observations2D& observations, const Rig& rig,
                          const KinematicModel& model, const ModelFit& init,
                          const ReprojectionObjectiveOptions& objective,
                          const MlpTrajectoryOptions& options, uint64_t seed,
                          ProgressSink* progress) {
  const auto start = std::chrono::steady_clock::now();
  MlpTrajectoryProblem problem(observations, rig, model, init, objective, options, seed);
  problem.set_progress(progress);
  const double pretrain_initial = problem.Optimize(true, options.pretrain_iterations);
  const double pretrain_final = problem.PretrainLoss(nullptr);
  const double initial = problem.Objective(nullptr);
  problem.Optimize(false, options.iterations);
  const double final_cost = problem.Objective(nullptr);
  ModelFit fit = problem.Fit();
  fit.summary.iterations = options.iterations;
  fit.summary.initial_cost = initial;
  fit.summary.final_cost = final_cost;
  // AdamW runs a fixed number of iterations and has no convergence test:
  // "converged" here means the objective ended finite and no higher than it
  // started.
  fit.summary.converged = std::isfinite(final_cost) && final_cost <= initial;
  fit.summary.solves = 1;
  fit.summary.solves_not_converged = fit.summary.converged ? 0 : 1;
  fit.frame_converged.assign(observations.num_frames(), fit.summary.converged ? 1 : 0);
  fit.summary.message = StrCat("MLP trajectory: ", options.pretrain_iterations,
                               " pretraining iterations (loss ", pretrain_initial, " -> ",
                               pretrain_final, "), ", options.iterations,
                               " AdamW iterations on the reprojection objective (", initial,
                               " -> ", final_cost, ")");
  fit.summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return fit;
}

}  // namespace hb
