#pragma once

// The paper's implicit-function trajectory (section F.1, F.5) for the
// `end_to_end` method with `trajectory: mlp`: a multi-layer perceptron
// f_phi: t -> theta(t) from recording time to joint coordinates, fitted
// jointly with the subject's scales and marker offsets to the 2D keypoints of
// every camera through the reprojection objective of
// methods/reprojection_objective.h (paper F.4), by AdamW with an exponentially
// decaying learning rate. docs/methods/end_to_end_mlp.md gives the equations.
//
// Representation (all per trial):
//   tau_t  = pi (t_t - t_0) / (t_{T-1} - t_0)             time prescaled to [0, pi]
//   e(tau) = [sin(w_0 tau), cos(w_0 tau), ..., sin(w_{L-1} tau), cos(w_{L-1} tau)]
//            w_k = w_max^(k / (L - 1)), w_max = max(1, (T - 1) / 2)   (L = encoding_frequencies)
//   y      = W_n relu(... relu(W_1 e + b_1) ...) + b_n   (one output per coordinate)
//   q_i    = lower_i + (upper_i - lower_i) sigmoid(y_i)    limited coordinates
//   q_i    = mean_i + spread_i y_i                          unlimited ones (root pose)
// so every joint angle stays inside its limits at every time. Scales are
// optimised directly and projected onto [0.5, 2] after every step; offsets
// (metres, marker body frame) are free, held near zero by L_beta.
// Gradients are analytic end to end: Camera::Project's d pixel / d point,
// KinematicModel::Evaluate's Jacobians, the output map and the MLP backward
// pass (Eigen matrix products over the batch of frames).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/data.h"
#include "core/kinematics.h"
#include "core/options.h"
#include "core/plugins.h"
#include "methods/model_fit.h"
#include "methods/reprojection_objective.h"

namespace hb {


struct MlpTrajectoryOptions {
  // Widths of the hidden layers (ReLU), input to output. The CPU default was
  // chosen by measurement (docs/methods/end_to_end_mlp.md): a 300-frame trial
  // fits in tens of seconds on one core.
  std::vector<int> hidden_widths = {128, 128, 128};
  // Number L of sinusoid frequencies of the positional encoding; the network
  // input has 2 L entries (a sine and a cosine per frequency). The paper's
  // "encoding dimension 17" read as 17 frequencies.
  int encoding_frequencies = 17;
  // AdamW iterations on the reprojection objective (full batch: every frame
  // in every iteration).
  int iterations = 2000;
  // Learning rate decays exponentially from initial (iteration 0) to final
  // (last iteration): lr_k = initial (final / initial)^(k / (N - 1)).
  double learning_rate_initial = 1e-3;
  double learning_rate_final = 1e-5;
  // AdamW (Loshchilov & Hutter 2019, as optax.adamw): moment decays, the
  // denominator's epsilon and the decoupled weight decay, which applies to the
  // network's weights and biases only (not to scales or offsets).
  double beta1 = 0.8;
  double beta2 = 0.999;
  double epsilon = 1e-8;
  double weight_decay = 1e-5;
  // Supervised AdamW iterations fitting the network to the initial
  // trajectory (mean squared coordinate error, metres counted in units of
  // 0.1 m) before the reprojection objective, same learning-rate schedule.
  int pretrain_iterations = 500;

  // The paper's sizes (F.5): hidden widths 128, 256, 512, 1024, 2048, 2048,
  // 4096; 40000 iterations; learning rate 1e-4 -> 1e-7. Far too slow on a
  // CPU (docs/methods/end_to_end_mlp.md has the measured speed).
  static MlpTrajectoryOptions PaperPreset();
  // Throws hb::Error "MlpTrajectoryOptions::field = value. Violated
  // constraint: rule" for the first bad field.
  void Check() const;
  static const OptionFields<MlpTrajectoryOptions>& Fields();
};

// Fits the MLP trajectory, scales and offsets to the 2D keypoints, starting
// from `init` (the two-stage fit: its coordinates are the pretraining target,
// its scales and offsets the starting values; rows of kFailed frames are not
// used). Returns the coordinates evaluated at every frame (frame_status
// kValid where the frame had detections, kInterpolated where it had none),
// scales, offsets and a SolverSummary (iterations, initial/final objective
// total, seconds). Deterministic for a given seed (weights initialised from
// core/random.h Rng seeded by `seed`), single-threaded. Throws hb::Error for
// bad options, sizes of `init` that do not match the model or the
// observations, an `init` without a usable frame, observations whose cameras
// do not match the rig, or fewer than two frames. `progress` (nullable) is
// told every iteration of the stages "mlp: pretraining" (the loss) and "mlp:
// AdamW" (the objective); it does not change the fit.
ModelFit FitMlpTrajectory(const Observations2D& observations, const Rig& rig,
                          const KinematicModel& model, const ModelFit& init,
                          const ReprojectionObjectiveOptions& objective,
                          const MlpTrajectoryOptions& options, uint64_t seed,
                          ProgressSink* progress = nullptr);

// ---- Building blocks, exposed for tests and benchmarks ----

// tau_t = pi (t_t - t_0) / (t_{T-1} - t_0). Needs T >= 2 increasing times.
Eigen::VectorXd PrescaledTime(const std::vector<double>& timestamps_s);

// w_k = w_max^(k / (L - 1)), k = 0..L-1, w_max = max(1, (T - 1) / 2) in
// radians per unit of prescaled time: from half a period over the trial (no
// wrap-around of the lowest frequency) to a period of four frames (below the
// Nyquist rate of the sampled trajectory, so no frequency aliases). L = 1
// gives w_0 = 1.
Eigen::VectorXd EncodingFrequencies(int num_frequencies, int num_frames);

// [2L x T]: column t = (sin(w_0 tau_t), cos(w_0 tau_t), sin(w_1 tau_t), ...).
Eigen::MatrixXd PositionalEncoding(const Eigen::VectorXd& tau, const Eigen::VectorXd& frequencies);

// lr_k = initial (final / initial)^(k / (N - 1)) for k in [0, N-1]; N = 1
// gives the initial rate.
double LearningRate(double initial, double final_rate, int iteration, int num_iterations);

// AdamW state over one flat parameter vector.
struct AdamWState {
  Eigen::VectorXd m;  // first moment
  Eigen::VectorXd v;  // second moment
  int step = 0;       // steps taken
};

// One AdamW step (optax.adamw order): m = b1 m + (1-b1) g, v = b2 v + (1-b2) g^2,
// m^ = m / (1 - b1^k), v^ = v / (1 - b2^k),
// x -= lr (m^ / (sqrt(v^) + eps) + decay_mask * weight_decay * x).
// `decay_mask` holds 1 where weight decay applies and 0 elsewhere (same size
// as x). State vectors are sized on the first call.
void AdamWStep(const Eigen::VectorXd& gradient, const Eigen::VectorXd& decay_mask, double lr,
               const MlpTrajectoryOptions& options, AdamWState* state, Eigen::VectorXd* x);

// A fully connected ReLU network over a batch of columns, its parameters in
// one flat vector (layer by layer: W_l column-major [out x in], then b_l).
class Mlp {
 public:
  // Sizes must be positive (HB_CHECK: callers check options first).
  Mlp(int num_inputs, const std::vector<int>& hidden_widths, int num_outputs);
  int num_inputs() const { return widths_.front(); }
  int num_outputs() const { return widths_.back(); }
  int num_parameters() const { return num_parameters_; }
  int num_layers() const { return static_cast<int>(widths_.size()) - 1; }
  // Offsets of layer l's weight matrix and bias in the flat vector.
  int weight_offset(int l) const { return weight_offsets_[l]; }
  int bias_offset(int l) const { return weight_offsets_[l] + widths_[l + 1] * widths_[l]; }
  const std::vector<int>& widths() const { return widths_; }

  // He-normal weights N(0, 2 / fan_in) and zero biases for the hidden layers;
  // N(0, (0.1)^2 / fan_in) for the last layer, whose bias is `output_bias`.
  Eigen::VectorXd Initialize(const Eigen::VectorXd& output_bias, uint64_t seed) const;

  // Forward pass on inputs [num_inputs x B]; keeps the activations for
  // Backward. Returns [num_outputs x B].
  const Eigen::MatrixXd& Forward(const Eigen::Ref<const Eigen::VectorXd>& parameters,
                                 const Eigen::MatrixXd& inputs);
  // Backward pass of the last Forward: d loss / d outputs [num_outputs x B] ->
  // d loss / d parameters, accumulated (+=) into `gradient`.
  void Backward(const Eigen::Ref<const Eigen::VectorXd>& parameters,
                const Eigen::MatrixXd& doutputs, Eigen::VectorXd* gradient);

 private:
  std::vector<int> widths_;
  std::vector<int> weight_offsets_;
  int num_parameters_ = 0;
  std::vector<Eigen::MatrixXd> activations_;  // [layer] input to layer l (post-ReLU)
  Eigen::MatrixXd output_;
  Eigen::MatrixXd delta_;
  Eigen::MatrixXd delta_next_;
};

// The optimisation problem behind FitMlpTrajectory, with its parameters in one
// flat vector x = [network parameters | scales (G) | offsets (M x 3, row-major)].
class MlpTrajectoryProblem {
 public:
  // Validates the inputs as FitMlpTrajectory does and initialises the network
  // from `seed` (not pretrained), scales and offsets from `init`.
  MlpTrajectoryProblem(const Observations2D& observations, const Rig& rig,
                       const KinematicModel& model, const ModelFit& init,
                       const ReprojectionObjectiveOptions& objective,
                       const MlpTrajectoryOptions& options, uint64_t seed);

  int num_parameters() const { return static_cast<int>(x_.size()); }
  int num_network_parameters() const { return mlp_.num_parameters(); }
  const Eigen::VectorXd& parameters() const { return x_; }
  void set_parameters(const Eigen::VectorXd& x);
  // 1 on network parameters, 0 on scales and offsets.
  const Eigen::VectorXd& decay_mask() const { return decay_mask_; }
  const Mlp& mlp() const { return mlp_; }

  // [T x Q] coordinates of the current parameters at every frame.
  CoordinateTrajectory Coordinates();
  // The current parameters as a fit (coordinates, scales, offsets, statuses).
  ModelFit Fit();

  // The reprojection objective's total (EvaluateReprojectionObjective of
  // Fit()) and, when `gradient` is not null, its gradient w.r.t. x.
  double Objective(Eigen::VectorXd* gradient);
  // Pretraining loss 1/(T' Q) sum ((q - q_init) / u)^2 over the T' usable
  // frames of init (u = 1 rad, 0.1 m) and its gradient w.r.t. x (zero on
  // scales and offsets).
  double PretrainLoss(Eigen::VectorXd* gradient);

  // Runs `iterations` AdamW steps on PretrainLoss (pretrain) or Objective,
  // from fresh moments, with the exponential schedule. Returns the loss
  // before the first step. Tells the progress sink (set_progress) the loss
  // at every step: iteration k of `iterations` is the loss after k steps.
  double Optimize(bool pretrain, int iterations);
  // Where Optimize reports (nullable, the default); never changes a number.
  void set_progress(ProgressSink* progress) { progress_ = progress; }

 private:
  // Network outputs -> coordinates [Q x T] and dq/dy [Q x T].
  void MapOutputs(const Eigen::MatrixXd& y, Eigen::MatrixXd* q, Eigen::MatrixXd* dq_dy) const;
  void ProjectScales();

  const Observations2D& observations_;
  const Rig& rig_;
  const KinematicModel& model_;
  ReprojectionObjectiveOptions objective_;
  MlpTrajectoryOptions options_;
  int num_frames_;
  Mlp mlp_;
  Eigen::MatrixXd encoding_;             // [2L x T]
  Eigen::VectorXd x_;
  Eigen::VectorXd decay_mask_;
  std::vector<int> keypoint_marker_;     // [J] marker index or -1
  std::vector<PointStatus> frame_status_;
  // Output map: limited coordinates use lower/upper, others mean/spread;
  // held ones (the init's unobserved coordinates) are their neutral value.
  std::vector<bool> bounded_;
  std::vector<bool> held_;
  Eigen::VectorXd neutral_;
  std::vector<int> held_scales_;  // reset to 1 after every step
  Eigen::VectorXd lower_, upper_, mean_, spread_;
  // Pretraining target [Q x T] and the usable-frame mask.
  Eigen::MatrixXd target_;
  std::vector<bool> target_usable_;
  Eigen::VectorXd target_unit_;  // [Q] 1 rad or 0.1 m
  KinematicsResult kinematics_;
  double normalisation_ = 0;     // 1 / (T J C)
  ProgressSink* progress_ = nullptr;
};

}  // namespace hb
