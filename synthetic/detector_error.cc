// The error model of the synthetic_error detector (synthetic/detector_error.h): the
// stages of DetectWithDetails, from the projected slots to the emitted detections.
// Its options, presets and registration are in synthetic/detector_error_options.cc.
#include "synthetic/detector_error.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/random.h"
#include "synthetic/rigs.h"

namespace hb {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kMinConfidence = 1e-9;

// Adjacent digits whose labels a detector confuses, and their keypoints in
// corresponding order (base to tip).
const char* const kDigits[5] = {"thumb", "index", "middle", "ring", "little"};
std::vector<std::string> DigitKeypointNames(int digit) {
  const std::string d = kDigits[digit];
  if (digit == 0) return {d + "_cmc", d + "_mcp", d + "_ip", d + "_tip"};
  return {d + "_mcp", d + "_pip", d + "_dip", d + "_tip"};
}

// A keypoint labelled on the skin: its radius and the segments (pairs of
// keypoint indices, proximal to distal) whose mean direction is the local
// bone direction at the keypoint.
struct SurfaceJoint {
  double radius_m = 0;
  bool tip = false;  // a fingertip: the end of the digit, labelled on its outline
  std::vector<std::pair<int, int>> segments;
};

// The unit mean of the segments' unit directions in frame t; zero when
// undefined (a missing or degenerate segment, opposite directions).
Eigen::Vector3d BoneDirection(const Points3D& p, int t, const SurfaceJoint& joint) {
  Eigen::Vector3d sum(0, 0, 0);
  for (const auto& [a, b] : joint.segments) {
    const Eigen::Vector3d seg = p.at(t, b) - p.at(t, a);
    const double n = seg.norm();
    if (!(n > 1e-12) || !std::isfinite(n)) return Eigen::Vector3d::Zero();
    sum += seg / n;
  }
  const double n = sum.norm();
  return n > 1e-12 ? Eigen::Vector3d(sum / n) : Eigen::Vector3d::Zero();
}

// The point camera centre `eye` sees labelled for a keypoint at `p` with bone
// direction d (unit) and skin radius r. A joint: the skin point facing the
// camera on the circle of radius r around the bone, p + r v_perp / |v_perp|.
// A fingertip (the end of the digit): the fingertip cap is a hemisphere of
// radius r centred at o = p - r d, and the annotator marks the end of its
// outline, o + r w / |w| with w the part of d perpendicular to the line of
// sight (p itself in a side view); seen end-on, the cap's centre facing the
// camera. Looking exactly along the bone at a joint: p.
Eigen::Vector3d SurfacePoint(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double r,
                             bool tip, const Eigen::Vector3d& eye) {
  if (!tip) {
    const Eigen::Vector3d v = eye - p;
    const Eigen::Vector3d v_perp = v - v.dot(d) * d;
    const double n = v_perp.norm();
    return n > 1e-12 ? Eigen::Vector3d(p + r * v_perp / n) : p;
  }
  const Eigen::Vector3d o = p - r * d;
  const Eigen::Vector3d u = (eye - o).normalized();
  const Eigen::Vector3d w = d - d.dot(u) * u;
  const double n = w.norm();
  return n > 1e-12 ? Eigen::Vector3d(o + r * w / n) : Eigen::Vector3d(o + r * u);
}

double Sigmoid(double x) { return 1 / (1 + PortableExp(-x)); }

// A 2D axis-aligned box in pixels; empty until extended.
struct Box {
  double u0 = std::numeric_limits<double>::infinity(), v0 = u0;
  double u1 = -std::numeric_limits<double>::infinity(), v1 = u1;
  bool empty() const { return !(u1 >= u0); }
  void Extend(const Eigen::Vector2d& q) {
    u0 = std::min(u0, q.x());
    v0 = std::min(v0, q.y());
    u1 = std::max(u1, q.x());
    v1 = std::max(v1, q.y());
  }
};

// What one slot (t, c, j) holds before the scale is known: the pixel is
// base + s * noise for inliers and swapped slots, fixed for outliers.
struct Slot {
  DetectionKind kind = DetectionKind::kMissing;
  bool occluded = false;        // of the keypoint whose detection fills the slot
  Eigen::Vector2d truth{kNaN, kNaN};  // true pixel of the slot's own keypoint
  Eigen::Vector2d base{kNaN, kNaN};   // true pixel of the detected keypoint, or outlier pixel
  Eigen::Vector2d noise{0, 0};        // unscaled noise (difficulty and occlusion applied)
  Eigen::Vector2d centre{kNaN, kNaN};  // projected joint centre of the slot's own keypoint
  Eigen::Vector2d jitter{0, 0};       // unscaled noise of an unoccluded inlier (bursts)
  double confidence_z = 0;            // standard normal draw for the confidence noise
};

}  // namespace

// ---------------------------------------------------------------------------
// The detector
// ---------------------------------------------------------------------------

SyntheticErrorDetector::SyntheticErrorDetector(const SyntheticErrorOptions& options)
    : options_(options) {
  options_.Check();
}

Observations2D SyntheticErrorDetector::Detect(const DetectorInput& input) const {
  return DetectWithDetails(input).observations;
}

namespace {

// The slots of a trial, one per (frame, camera, keypoint), and what the
// stages of DetectWithDetails share about them.
struct SlotGrid {
  int T = 0, C = 0, J = 0;
  std::vector<Slot> slots;                 // [T][C][J]
  std::vector<Eigen::Vector3d> labelled;   // [T][C][J] labelled 3D point, NaN where unseen
  std::vector<Box> hand_box;               // [T][C] hand box of the joint centres
  std::vector<char> is_hand;               // [J]

  size_t Index(int t, int c, int j) const { return (static_cast<size_t>(t) * C + c) * J + j; }
  size_t View(int t, int c) const { return static_cast<size_t>(t) * C + c; }
};

// The options' difficulty normalised to mean 1 over the set, or the default.
std::vector<double> NormalisedDifficulty(const SyntheticErrorOptions& o, const KeypointSet& keypoints,
                                         const std::string& who) {
  const int J = keypoints.size();
  std::vector<double> difficulty = o.difficulty;
  if (difficulty.empty()) {
    difficulty = DefaultDifficulty(keypoints);
  } else {
    if (static_cast<int>(difficulty.size()) != J)
      HB_THROW(who, ": difficulty has ", difficulty.size(), " values; keypoint set '",
               keypoints.name(), "' has ", J, " keypoints");
    double sum = 0;
    for (double d : difficulty) sum += d;
    for (double& d : difficulty) d *= J / sum;
  }
  return difficulty;
}

// The digits' keypoints (base to tip; -1 where the set lacks one).
std::vector<std::vector<int>> DigitChains(const KeypointSet& keypoints) {
  std::vector<std::vector<int>> digit_chain(5);
  for (int d = 0; d < 5; ++d)
    for (const std::string& name : DigitKeypointNames(d))
      digit_chain[d].push_back(keypoints.Find(name));
  return digit_chain;
}

// Surface labelling: each hand_21 keypoint with a skin radius, its radius
// (times the subject's hand scale) and its bone segments; none without
// surface_bias.
std::vector<SurfaceJoint> SurfaceJoints(const SyntheticErrorOptions& o, const GroundTruth& gt,
                                        const KeypointSet& keypoints,
                                        const std::vector<std::vector<int>>& digit_chain) {
  std::vector<SurfaceJoint> surface(keypoints.size());
  if (!o.surface_bias) return surface;
  double hand_scale = 1;
  for (size_t g = 0; g < gt.scale_group_names.size() && g < gt.scales.size(); ++g)
    if (gt.scale_group_names[g] == "hand") hand_scale = gt.scales[g];
  const int wrist = keypoints.Find("wrist");
  auto add = [&](int j, std::vector<std::pair<int, int>> segments, bool tip) {
    if (j < 0) return;
    for (const auto& [a, b] : segments)
      if (a < 0 || b < 0) return;  // a neighbour is missing: no direction, no bias
    surface[j].radius_m = o.skin_radius_scale * hand_scale * DefaultSkinRadius(keypoints.Name(j));
    surface[j].tip = tip;
    surface[j].segments = std::move(segments);
  };
  // The wrist: towards the middle MCP (along the third metacarpal).
  add(wrist, {{wrist, digit_chain[2][0]}}, false);
  for (int d = 0; d < 5; ++d) {
    const std::vector<int>& k = digit_chain[d];
    // The base joint: the metacarpal (wrist to MCP) and the proximal
    // phalanx; the thumb's CMC: its metacarpal only (the wrist is not on
    // the thumb's ray).
    if (d == 0)
      add(k[0], {{k[0], k[1]}}, false);
    else
      add(k[0], {{wrist, k[0]}, {k[0], k[1]}}, false);
    add(k[1], {{k[0], k[1]}, {k[1], k[2]}}, false);
    add(k[2], {{k[1], k[2]}, {k[2], k[3]}}, false);
    add(k[3], {{k[2], k[3]}}, true);
  }
  return surface;
}

// True pixels of what each camera sees (the labelled points), the joint
// centres' pixels, and each view's hand box (of the joint centres).
SlotGrid ProjectSlots(const Rig& rig, const GroundTruth& gt, const KeypointSet& keypoints,
                      const std::vector<SurfaceJoint>& surface) {
  SlotGrid grid;
  grid.T = gt.keypoints_in_world.num_frames();
  grid.C = static_cast<int>(rig.size());
  grid.J = keypoints.size();
  const int T = grid.T, C = grid.C, J = grid.J;
  const size_t n_slots = static_cast<size_t>(T) * C * J;
  grid.slots.resize(n_slots);
  grid.labelled.assign(n_slots, Eigen::Vector3d(kNaN, kNaN, kNaN));
  grid.hand_box.resize(static_cast<size_t>(T) * C);
  grid.is_hand.assign(J, 0);
  for (int h : keypoints.hand_indices()) grid.is_hand[h] = 1;
  for (int c = 0; c < C; ++c) {
    const ViewCheck view(rig[c]);
    const Eigen::Vector3d eye = rig[c].CenterInWorld();
    for (int t = 0; t < T; ++t)
      for (int j = 0; j < J; ++j) {
        const Eigen::Vector3d& p = gt.keypoints_in_world.at(t, j);
        const std::optional<Eigen::Vector2d> q = view.Project(p);
        if (!q) continue;
        Slot& s = grid.slots[grid.Index(t, c, j)];
        s.kind = DetectionKind::kInlier;
        s.truth = *q;
        s.base = *q;
        s.centre = *q;
        grid.labelled[grid.Index(t, c, j)] = p;
        if (!surface[j].segments.empty() && surface[j].radius_m > 0) {
          const Eigen::Vector3d d = BoneDirection(gt.keypoints_in_world, t, surface[j]);
          if (d.squaredNorm() > 0) {
            const Eigen::Vector3d x = SurfacePoint(p, d, surface[j].radius_m, surface[j].tip, eye);
            grid.labelled[grid.Index(t, c, j)] = x;
            s.truth = rig[c].Project(x);
            s.base = s.truth;
          }
        }
        s.occluded = !gt.occluded.empty() && gt.occluded[grid.Index(t, c, j)] != 0;
        if (grid.is_hand[j]) grid.hand_box[grid.View(t, c)].Extend(*q);
      }
  }
  return grid;
}

// Hand-size factor per view: a top-down detector sees a resized crop, so
// its pixel error grows with the hand's size in the image. All 1 without
// scale_with_hand_size.
std::vector<double> HandSizeFactors(const std::vector<Box>& hand_box, bool scale_with_hand_size) {
  std::vector<double> size_factor(hand_box.size(), 1.0);
  if (!scale_with_hand_size) return size_factor;
  double sum = 0;
  size_t n = 0;
  for (size_t v = 0; v < hand_box.size(); ++v) {
    if (hand_box[v].empty()) continue;
    size_factor[v] = std::hypot(hand_box[v].u1 - hand_box[v].u0, hand_box[v].v1 - hand_box[v].v0);
    sum += size_factor[v];
    ++n;
  }
  // Views without a visible hand (or a one-point hand) keep factor 1.
  const double mean = n ? sum / n : 0;
  for (size_t v = 0; v < hand_box.size(); ++v)
    size_factor[v] = hand_box[v].empty() || !(mean > 0) || !(size_factor[v] > 0)
                         ? 1.0
                         : size_factor[v] / mean;
  return size_factor;
}

// The seeds of the detector's random streams, from the trial's seed and the
// options' own.
struct StreamSeeds {
  uint64_t noise, event, swap, swap_chain, burst;
};

StreamSeeds Seeds(uint64_t trial_seed, uint64_t options_seed) {
  const uint64_t base_seed = DeriveSeed(DeriveSeed(trial_seed, options_seed), "synthetic_error");
  return {DeriveSeed(base_seed, "noise"), DeriveSeed(base_seed, "events"),
          DeriveSeed(base_seed, "swaps"), DeriveSeed(base_seed, "swap_chain"),
          DeriveSeed(base_seed, "bursts")};
}

// Per (camera, keypoint): AR(1) noise, dropouts, outliers, confidence noise.
void DrawNoiseAndEvents(const SyntheticErrorOptions& o, const Rig& rig, const KeypointSet& keypoints,
                        double fps_hz, const std::vector<double>& difficulty,
                        const std::vector<double>& size_factor, const StreamSeeds& seeds,
                        SlotGrid* grid) {
  const double rho =
      o.jitter_correlation_s > 0 ? PortableExp(-1 / (fps_hz * o.jitter_correlation_s)) : 0;
  const double innovation_scale = std::sqrt(1 - rho * rho);
  const double t_scale = std::sqrt((o.dof - 2) / o.dof);  // unit variance per axis
  for (int c = 0; c < grid->C; ++c) {
    const Camera& cam = rig[c];
    for (int j = 0; j < grid->J; ++j) {
      Rng noise_rng(DeriveSeed(DeriveSeed(seeds.noise, cam.name()), keypoints.Name(j)));
      Rng event_rng(DeriveSeed(DeriveSeed(seeds.event, cam.name()), keypoints.Name(j)));
      Eigen::Vector2d ar(0, 0);
      for (int t = 0; t < grid->T; ++t) {
        // Fixed draws per frame, used or not (see the header).
        const Eigen::Vector2d e(t_scale * noise_rng.StudentT(o.dof),
                                t_scale * noise_rng.StudentT(o.dof));
        ar = t == 0 ? e : Eigen::Vector2d(rho * ar + innovation_scale * e);
        const double u_drop = event_rng.Uniform();
        const double u_outlier = event_rng.Uniform();
        const double u_x = event_rng.Uniform(), u_y = event_rng.Uniform();
        const double z = event_rng.Normal();
        Slot& s = grid->slots[grid->Index(t, c, j)];
        if (s.kind == DetectionKind::kMissing) continue;
        s.confidence_z = z;
        s.jitter = size_factor[grid->View(t, c)] * difficulty[j] * ar;
        if (u_drop < o.dropout_rate) {
          s.kind = DetectionKind::kDropped;
          continue;
        }
        if (u_outlier < o.outlier_rate) {
          Box box = grid->hand_box[grid->View(t, c)];
          if (!grid->is_hand[j] || box.empty()) {
            // A box of the hand's size centred on the point (or a point box).
            const double hw = box.empty() ? 0 : (box.u1 - box.u0) / 2;
            const double hh = box.empty() ? 0 : (box.v1 - box.v0) / 2;
            box = Box();
            box.Extend(s.truth - Eigen::Vector2d(hw, hh));
            box.Extend(s.truth + Eigen::Vector2d(hw, hh));
          }
          const double d = o.outlier_box_dilation_px;
          const double u0 = std::max(box.u0 - d, -0.5), u1 = std::min(box.u1 + d, cam.width() - 0.5);
          const double v0 = std::max(box.v0 - d, -0.5), v1 = std::min(box.v1 + d, cam.height() - 0.5);
          s.kind = DetectionKind::kOutlier;
          s.base = Eigen::Vector2d(u0 + u_x * (u1 - u0), v0 + u_y * (v1 - v0));
          continue;
        }
        s.noise = size_factor[grid->View(t, c)] * difficulty[j] *
                  (s.occluded ? o.occluded_error_factor : 1.0) * ar;
      }
    }
  }
}

// Two adjacent digits whose detections a swap exchanges.
struct DigitPair {
  std::string name;                         // stream name, e.g. "index-middle"
  int digit;                                // joins digits `digit` and `digit + 1`
  std::vector<std::pair<int, int>> joints;  // corresponding keypoints (a, b)
};

// The adjacent digit pairs with at least one pair of corresponding keypoints
// in the set.
std::vector<DigitPair> DigitPairs(const KeypointSet& keypoints) {
  std::vector<DigitPair> pairs;
  for (int d = 0; d + 1 < 5; ++d) {
    DigitPair p{std::string(kDigits[d]) + "-" + kDigits[d + 1], d, {}};
    const std::vector<std::string> a = DigitKeypointNames(d), b = DigitKeypointNames(d + 1);
    for (size_t k = 0; k < a.size(); ++k)
      if (keypoints.Find(a[k]) >= 0 && keypoints.Find(b[k]) >= 0)
        p.joints.emplace_back(keypoints.Find(a[k]), keypoints.Find(b[k]));
    if (!p.joints.empty()) pairs.push_back(std::move(p));
  }
  return pairs;
}

// Persistent swaps: a two-state chain per (camera, pair) with P(enter) =
// swap_rate / ((1 - swap_rate) L) and P(leave) = 1 / L per frame, L the
// mean episode in frames: the stationary swapped share is swap_rate and an
// episode lasts L frames on average (geometric). Frame 0 starts from the
// stationary distribution. Sets *p_enter and *p_leave (0 without persistent
// swaps); throws hb::Error when the episodes are too short for swap_rate.
void SwapChainProbabilities(const SyntheticErrorOptions& o, double fps_hz, const std::string& who,
                            double* p_enter, double* p_leave) {
  *p_enter = 0;
  *p_leave = 0;
  if (!(o.swap_duration_s > 0 && o.swap_rate > 0)) return;
  const double episode_frames = fps_hz * o.swap_duration_s;
  if (o.swap_rate >= 1) {
    *p_enter = 1;
    return;
  }
  const double min_frames = std::max(1.0, o.swap_rate / (1 - o.swap_rate));
  // Rounded for the message (0.9 frames, not 0.8999999999999999).
  auto rounded = [](double x) { return FormatDouble(std::round(x * 1e6) / 1e6); };
  if (episode_frames < min_frames)
    HB_THROW(who, ": swap_duration_s = ", FormatDouble(o.swap_duration_s), " s is ",
             rounded(episode_frames), " frames at ", FormatDouble(fps_hz),
             " Hz; a swap episode with swap_rate = ", FormatDouble(o.swap_rate),
             " must last at least ", rounded(min_frames),
             " frames on average (at least one frame and swap_rate / (1 - swap_rate)); "
             "raise swap_duration_s to at least ",
             rounded(min_frames / fps_hz), " s, or set it to 0 for independent swaps");
  *p_leave = 1 / episode_frames;
  *p_enter = o.swap_rate / ((1 - o.swap_rate) * episode_frames);
}

// Finger swaps per (frame, camera, adjacent digit pair): the two digits'
// detections exchange labels where both are visible.
void ApplySwaps(const SyntheticErrorOptions& o, const Rig& rig, const KeypointSet& keypoints,
                double fps_hz, const std::string& who, const StreamSeeds& seeds, SlotGrid* grid) {
  const std::vector<DigitPair> pairs = DigitPairs(keypoints);
  const bool persistent_swaps = o.swap_duration_s > 0;
  double p_enter = 0, p_leave = 0;
  SwapChainProbabilities(o, fps_hz, who, &p_enter, &p_leave);
  for (int c = 0; c < grid->C; ++c) {
    std::vector<Rng> pair_rngs;
    for (const DigitPair& p : pairs)
      pair_rngs.emplace_back(DeriveSeed(
          DeriveSeed(persistent_swaps ? seeds.swap_chain : seeds.swap, rig[c].name()), p.name));
    std::vector<char> chain_swapped(pairs.size(), 0);
    for (int t = 0; t < grid->T; ++t) {
      std::vector<char> digit_swapped(5, 0);
      for (size_t p = 0; p < pairs.size(); ++p) {
        const double u = pair_rngs[p].Uniform();
        if (persistent_swaps) {
          chain_swapped[p] = t == 0 ? u < o.swap_rate
                                    : (chain_swapped[p] ? !(u < p_leave) : u < p_enter);
          if (!chain_swapped[p]) continue;
        } else if (!(u < o.swap_rate)) {
          continue;
        }
        const int da = pairs[p].digit;
        if (digit_swapped[da] || digit_swapped[da + 1]) continue;
        digit_swapped[da] = digit_swapped[da + 1] = 1;
        for (const auto& [a, b] : pairs[p].joints) {
          Slot& sa = grid->slots[grid->Index(t, c, a)];
          Slot& sb = grid->slots[grid->Index(t, c, b)];
          if (sa.kind == DetectionKind::kMissing || sb.kind == DetectionKind::kMissing) continue;
          // Exchange what was detected, keep each slot's own truth.
          std::swap(sa.kind, sb.kind);
          std::swap(sa.base, sb.base);
          std::swap(sa.noise, sb.noise);
          std::swap(sa.occluded, sb.occluded);
          if (sa.kind == DetectionKind::kInlier) sa.kind = DetectionKind::kSwapped;
          if (sb.kind == DetectionKind::kInlier) sb.kind = DetectionKind::kSwapped;
        }
      }
    }
  }
}

// Bursts per (camera, digit): a confidently wrong detection of the digit's
// occluded points, displaced by a 3D offset drawn when the burst starts.
// After the swaps, so that a burst sits only on a slot whose own keypoint
// is occluded. Fixed draws per frame: start, end, three normals.
void ApplyBursts(const SyntheticErrorOptions& o, const Rig& rig, const GroundTruth& gt,
                 double fps_hz, const std::vector<std::vector<int>>& digit_chain,
                 const StreamSeeds& seeds, SlotGrid* grid) {
  if (!(o.burst_rate > 0 && !gt.occluded.empty())) return;
  const double burst_frames = fps_hz * o.burst_duration_s;
  const double p_end = burst_frames > 1 ? 1 / burst_frames : 1.0;
  for (int c = 0; c < grid->C; ++c) {
    const Camera& cam = rig[c];
    for (int d = 0; d < 5; ++d) {
      std::vector<int> chain;
      for (int j : digit_chain[d])
        if (j >= 0) chain.push_back(j);
      if (chain.empty()) continue;
      Rng rng(DeriveSeed(DeriveSeed(seeds.burst, cam.name()), kDigits[d]));
      bool active = false;
      Eigen::Vector3d offset(0, 0, 0);
      for (int t = 0; t < grid->T; ++t) {
        const double u_start = rng.Uniform(), u_end = rng.Uniform();
        const double g0 = rng.Normal(), g1 = rng.Normal(), g2 = rng.Normal();
        bool occluded = false;
        for (int j : chain) {
          const size_t i = grid->Index(t, c, j);
          occluded |= grid->slots[i].kind != DetectionKind::kMissing && gt.occluded[i] != 0;
        }
        if (active) {
          if (!occluded || u_end < p_end) active = false;
        } else if (occluded && u_start < o.burst_rate) {
          // The digit's mean segment length this frame (its size in 3D).
          double length = 0;
          int n = 0;
          for (size_t k = 0; k + 1 < chain.size(); ++k) {
            const double l = (gt.keypoints_in_world.at(t, chain[k + 1]) -
                              gt.keypoints_in_world.at(t, chain[k]))
                                 .norm();
            if (std::isfinite(l)) length += l, ++n;
          }
          const Eigen::Vector3d g(g0, g1, g2);
          if (n > 0 && length > 0 && g.norm() > 0) {
            offset = o.burst_offset_segments * (length / n) * g.normalized();
            active = true;
          }
        }
        if (!active) continue;
        for (int j : chain) {
          const size_t i = grid->Index(t, c, j);
          Slot& s = grid->slots[i];
          if (s.kind == DetectionKind::kMissing || s.kind == DetectionKind::kDropped ||
              gt.occluded[i] == 0)
            continue;
          s.kind = DetectionKind::kBurst;
          s.base = cam.Project(grid->labelled[i] + offset);
        }
      }
    }
  }
}

// The mean error over emitted detections as a function of the noise scale s:
// E(s) = (s A + O + sum_swapped,bursts |D + s m|) / N.
struct ErrorBudget {
  double inlier_sum = 0, fixed_sum = 0;
  size_t emitted = 0;
  std::vector<const Slot*> swapped;

  explicit ErrorBudget(const std::vector<Slot>& slots) {
    for (const Slot& s : slots) {
      switch (s.kind) {
        case DetectionKind::kInlier:
          inlier_sum += s.noise.norm();
          ++emitted;
          break;
        case DetectionKind::kOutlier:
          fixed_sum += (s.base - s.truth).norm();
          ++emitted;
          break;
        case DetectionKind::kSwapped:
        case DetectionKind::kBurst:
          swapped.push_back(&s);
          ++emitted;
          break;
        default:
          break;
      }
    }
  }

  double MeanError(double scale) const {
    double sum = scale * inlier_sum + fixed_sum;
    for (const Slot* s : swapped)
      sum += (s->base + scale * (s->kind == DetectionKind::kBurst ? s->jitter : s->noise) -
              s->truth)
                 .norm();
    return sum / emitted;
  }
};

// The noise scale s with E(s) = epe_px (emitted > 0). E is convex with
// E(0) = (O + sum |D|) / N, so bisection finds the unique crossing. Throws
// hb::Error when E(0) is already at or above the target, or no detection
// carries noise.
double SolveNoiseScale(const ErrorBudget& budget, const SyntheticErrorOptions& o,
                       const std::string& who) {
  const double floor_px = budget.MeanError(0);
  if (floor_px >= o.epe_px)
    HB_THROW(who, ": outliers, finger swaps and bursts alone give a mean error of ",
             FormatDouble(floor_px), " px, at or above the target epe_px = ",
             FormatDouble(o.epe_px), " px, for this rig and motion; lower outlier_rate (",
             FormatDouble(o.outlier_rate), "), swap_rate (", FormatDouble(o.swap_rate),
             "), burst_rate (", FormatDouble(o.burst_rate),
             "), outlier_box_dilation_px or burst_offset_segments, or raise epe_px");
  double lo = 0, hi = 1;
  for (int i = 0; budget.MeanError(hi) < o.epe_px; ++i) {
    if (i > 200)
      HB_THROW(who, ": cannot reach epe_px = ", FormatDouble(o.epe_px),
               " px: no detection carries noise (every emitted detection is an outlier)");
    hi *= 2;
  }
  for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (budget.MeanError(mid) < o.epe_px ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// Pixels and confidences of the emitted detections at noise scale `scale`,
// with their kinds and errors; returns the sum of the errors.
double EmitDetections(const SyntheticErrorOptions& o, const SlotGrid& grid, double scale,
                      SyntheticDetections* out) {
  double error_sum = 0;
  for (int t = 0; t < grid.T; ++t)
    for (int c = 0; c < grid.C; ++c)
      for (int j = 0; j < grid.J; ++j) {
        const size_t i = grid.Index(t, c, j);
        const Slot& s = grid.slots[i];
        out->kind[i] = s.kind;
        if (s.kind == DetectionKind::kMissing || s.kind == DetectionKind::kDropped) continue;
        const bool burst = s.kind == DetectionKind::kBurst;
        const Eigen::Vector2d q =
            s.kind == DetectionKind::kOutlier
                ? s.base
                : Eigen::Vector2d(s.base + scale * (burst ? s.jitter : s.noise));
        const double error = (q - s.truth).norm();
        // A burst is confidently wrong: its confidence is that of an
        // unoccluded inlier with the burst's noise term as its error.
        const bool failure = burst || s.kind == DetectionKind::kOutlier ||
                             s.kind == DetectionKind::kSwapped;
        const double logit =
            (burst ? o.confidence_offset -
                         o.confidence_slope * (scale * s.jitter).norm() / o.epe_px +
                         o.confidence_noise * s.confidence_z
                   : o.confidence_offset - o.confidence_slope * error / o.epe_px -
                         (s.occluded ? o.occluded_logit_drop : 0.0) +
                         o.confidence_noise * s.confidence_z) -
            (failure ? o.failure_logit_drop : 0.0);
        const double confidence = std::clamp(Sigmoid(logit), kMinConfidence, 1.0);
        out->observations.Set(t, c, j, q.x(), q.y(), confidence);
        out->error_px[i] = error;
        out->error_to_centre_px[i] = (q - s.centre).norm();
        error_sum += error;
      }
  return error_sum;
}

}  // namespace

SyntheticDetections SyntheticErrorDetector::DetectWithDetails(const DetectorInput& input) const {
  const SyntheticErrorOptions& o = options_;
  const std::string who = "synthetic_error detector (preset " + o.preset + ")";
  if (!input.ground_truth)
    HB_THROW(who, ": needs ground truth (3D keypoints) and there is none; synthetic_error "
             "works only on synthetic trials (data: {source: synthetic})");
  if (!input.rig || input.rig->empty()) HB_THROW(who, ": needs a rig with at least one camera");
  if (!input.keypoints) HB_THROW(who, ": needs the keypoint set of the trial");
  if (!(input.fps_hz > 0) || !std::isfinite(input.fps_hz))
    HB_THROW(who, ": frame rate ", input.fps_hz, " Hz is not allowed; it must be > 0");
  const GroundTruth& gt = *input.ground_truth;
  const Rig& rig = *input.rig;
  const KeypointSet& keypoints = *input.keypoints;
  const int T = gt.keypoints_in_world.num_frames();
  const int C = static_cast<int>(rig.size());
  const int J = keypoints.size();
  if (gt.keypoints_in_world.num_points() != J)
    HB_THROW(who, ": ground truth has ", gt.keypoints_in_world.num_points(),
             " keypoints per frame, keypoint set '", keypoints.name(), "' has ", J);
  if (input.num_frames > 0 && input.num_frames != T)
    HB_THROW(who, ": ground truth has ", T, " frames, the trial ", input.num_frames);
  const size_t n_slots = static_cast<size_t>(T) * C * J;
  if (!gt.occluded.empty() && gt.occluded.size() != n_slots)
    HB_THROW(who, ": ground-truth occlusion mask has ", gt.occluded.size(),
             " entries; expected frames x cameras x keypoints = ", T, " x ", C, " x ", J, " = ",
             n_slots, " (or none)");
  const std::vector<double> difficulty = NormalisedDifficulty(o, keypoints, who);

  // The slots' true pixels, then the random draws that make each a
  // detection (or none): noise and events, swaps, bursts.
  const std::vector<std::vector<int>> digit_chain = DigitChains(keypoints);
  SlotGrid grid = ProjectSlots(rig, gt, keypoints, SurfaceJoints(o, gt, keypoints, digit_chain));
  const std::vector<double> size_factor = HandSizeFactors(grid.hand_box, o.scale_with_hand_size);
  const StreamSeeds seeds = Seeds(input.seed, o.seed);
  DrawNoiseAndEvents(o, rig, keypoints, input.fps_hz, difficulty, size_factor, seeds, &grid);
  ApplySwaps(o, rig, keypoints, input.fps_hz, who, seeds, &grid);
  ApplyBursts(o, rig, gt, input.fps_hz, digit_chain, seeds, &grid);

  // Solve the noise scale s so that the mean error over emitted detections
  // equals epe_px.
  const ErrorBudget budget(grid.slots);
  SyntheticDetections out;
  out.observations = Observations2D(T, C, keypoints, input.fps_hz);
  out.kind.resize(n_slots);
  out.error_px.assign(n_slots, kNaN);
  out.error_to_centre_px.assign(n_slots, kNaN);
  out.labelled_in_world = grid.labelled;
  if (budget.emitted == 0) {
    for (size_t i = 0; i < n_slots; ++i) out.kind[i] = grid.slots[i].kind;
    out.measured_epe_px = kNaN;
    return out;
  }
  const double scale = SolveNoiseScale(budget, o, who);
  out.noise_scale = scale;
  out.measured_epe_px = EmitDetections(o, grid, scale, &out) / budget.emitted;
  return out;
}

}  // namespace hb
