// The options of the synthetic_error detector (synthetic/detector_error.h): the
// field list, the presets and worlds, the built-in keypoint difficulty and skin
// radii, the effective config and the registration. The error model itself is
// in synthetic/detector_error.cc.
#include "synthetic/detector_error.h"

#include <algorithm>
#include <limits>
#include <map>

#include "core/error.h"

namespace hb {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The presets, named after the paper's detectors (Table I EPE; docs/synthetic.md
// explains the other numbers). Order: name, epe, dof, jitter, outliers, swaps,
// dropouts, confidence offset.
struct PresetRow {
  const char* name;
  double epe_px, dof, jitter_s, outlier_rate, swap_rate, dropout_rate, confidence_offset;
};
const PresetRow kPresets[] = {
    {"rtm_hand5", 5.06, 4, 0.10, 0.010, 0.005, 0.010, 3.0},
    {"rtm_coco", 4.51, 4, 0.10, 0.015, 0.006, 0.010, 3.0},
    {"freihand", 3.27, 5, 0.10, 0.010, 0.004, 0.010, 3.0},
    {"hrnet_onehand10k", 23.88, 3, 0.05, 0.050, 0.020, 0.020, 2.5},
    {"halpe", 30.0, 3, 0.05, 0.100, 0.030, 0.030, 2.0},
};

// Raw difficulty by keypoint name: fingertips are hardest (small, often
// occluded, most labelling spread), MCPs and the wrist easiest; the MoVi arm
// points are broad anatomical landmarks with a body-model detector.
double RawDifficulty(const std::string& name) {
  static const std::map<std::string, double> kByName = {
      {"sternum", 1.2},      {"clavicle", 1.2},  {"shoulder", 1.1},  {"elbow_lateral", 1.0},
      {"elbow_medial", 1.1}, {"wrist_radial", 0.9}, {"wrist_ulnar", 0.9}, {"wrist", 0.75},
      {"thumb_cmc", 0.9},    {"thumb_mcp", 0.85}, {"thumb_ip", 1.0},  {"thumb_tip", 1.3}};
  const auto it = kByName.find(name);
  if (it != kByName.end()) return it->second;
  auto ends_with = [&](const char* suffix) {
    const std::string s = suffix;
    return name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0;
  };
  if (ends_with("_mcp")) return 0.8;
  if (ends_with("_pip")) return 0.95;
  if (ends_with("_dip")) return 1.1;
  if (ends_with("_tip")) return 1.35;
  return 1.0;
}

// Skin radius at scale 1 by hand_21 name, metres: the distance from the joint
// centre to the skin a detector labels (half the breadth of the digit at the
// joint; the wrist and MCPs: half the thickness of wrist and palm there).
// docs/synthetic.md "Surface labelling" gives the evidence for each value.
const std::map<std::string, double>& SkinRadii() {
  static const auto* radii = new std::map<std::string, double>{
      {"wrist", 0.018},      {"thumb_cmc", 0.015},  {"thumb_mcp", 0.011},  {"thumb_ip", 0.010},
      {"thumb_tip", 0.009},  {"index_mcp", 0.012},  {"index_pip", 0.010},  {"index_dip", 0.0085},
      {"index_tip", 0.0075}, {"middle_mcp", 0.012}, {"middle_pip", 0.010}, {"middle_dip", 0.0085},
      {"middle_tip", 0.0075}, {"ring_mcp", 0.011},  {"ring_pip", 0.0095}, {"ring_dip", 0.008},
      {"ring_tip", 0.007},   {"little_mcp", 0.010}, {"little_pip", 0.0085}, {"little_dip", 0.0075},
      {"little_tip", 0.0065}};
  return *radii;
}

}  // namespace

// ---------------------------------------------------------------------------
// Options and presets
// ---------------------------------------------------------------------------

const OptionFields<SyntheticErrorOptions>& SyntheticErrorOptions::Fields() {
  using O = SyntheticErrorOptions;
  static const auto* f =
      &(*new OptionFields<O>("SyntheticErrorOptions"))
           .Add("preset", &O::preset, "",
                "detector preset setting every other option; explicit keys win",
                Rule::OneOf(SyntheticErrorPresetNames()))
           .Add("world", &O::world, "",
                "realistic (surface labelling, persistent swaps, the confidence measured on "
                "real detections) or ideal (none of them); explicit keys win",
                Rule::OneOf(SyntheticErrorWorldNames()))
           .Add("epe_px", &O::epe_px, "px",
                "target mean Euclidean error over all emitted detections (outliers, swaps "
                "included)",
                Rule::Positive())
           .Add("dof", &O::dof, "", "Student-t degrees of freedom of the noise (1e9 ~ normal)",
                Rule::Greater(2))
           .Add("jitter_correlation_s", &O::jitter_correlation_s, "s",
                "AR(1) correlation time of the noise (0 = white)", Rule::NonNegative())
           .Add("outlier_rate", &O::outlier_rate, "",
                "probability a detection is uniform in the dilated hand box", Rule::UnitInterval())
           .Add("outlier_box_dilation_px", &O::outlier_box_dilation_px, "px",
                "dilation of the hand box outliers fall in", Rule::NonNegative())
           .Add("swap_rate", &O::swap_rate, "",
                "probability per (frame, camera, adjacent digit pair) that two digits swap labels",
                Rule::UnitInterval())
           .Add("dropout_rate", &O::dropout_rate, "",
                "probability a visible keypoint is not detected", Rule::Range(0, 1, false, true))
           .Add("occluded_error_factor", &O::occluded_error_factor, "",
                "noise multiplier for occluded keypoints", Rule::AtLeast(1))
           .Add("scale_with_hand_size", &O::scale_with_hand_size, "",
                "noise proportional to the view's hand box diagonal (top-down detectors work "
                "on resized crops)")
           .Add("occluded_logit_drop", &O::occluded_logit_drop, "",
                "confidence logit decrease for occluded keypoints", Rule::NonNegative())
           .Add("failure_logit_drop", &O::failure_logit_drop, "",
                "confidence logit decrease for outliers, swapped and burst detections",
                Rule::NonNegative())
           .Add("confidence_offset", &O::confidence_offset, "",
                "a in confidence = sigmoid(a - b error / epe_px - drops + noise)")
           .Add("confidence_slope", &O::confidence_slope, "",
                "b in confidence = sigmoid(a - b error / epe_px - drops + noise); 0 = no "
                "dependence on an inlier's error",
                Rule::NonNegative())
           .Add("confidence_noise", &O::confidence_noise, "",
                "standard deviation of the confidence logit noise", Rule::NonNegative())
           .Add("difficulty", &O::difficulty, "",
                "per-keypoint error multipliers (normalised to mean 1); empty = built-in",
                Rule::Positive())
           .Add("surface_bias", &O::surface_bias, "",
                "hand keypoints labelled on the skin facing each camera (skin radius from hand "
                "anthropometry) instead of at the joint centre")
           .Add("skin_radius_scale", &O::skin_radius_scale, "",
                "multiplier of the skin radii (1 = the anthropometry)", Rule::NonNegative())
           .Add("swap_duration_s", &O::swap_duration_s, "s",
                "mean length of a finger-swap episode (0 = independent per frame)",
                Rule::NonNegative())
           .Add("burst_rate", &O::burst_rate, "",
                "probability per (frame, camera, occluded digit) that a burst of confident wrong "
                "detections starts",
                Rule::UnitInterval())
           .Add("burst_duration_s", &O::burst_duration_s, "s",
                "mean length of a burst (at most one frame: one frame)", Rule::NonNegative())
           .Add("burst_offset_segments", &O::burst_offset_segments, "",
                "displacement of a burst's detections, in mean segment lengths of the digit",
                Rule::Positive())
           .Add("seed", &O::seed, "", "combined with the task seed")
           // The preset in its world first, then every explicit key on top.
           .Preset({"preset", "world"},
                   [](O* o) { *o = SyntheticErrorPreset(o->preset, o->world); });
  return *f;
}

void SyntheticErrorOptions::Check() const { Fields().Check(*this); }

std::vector<std::string> SyntheticErrorPresetNames() {
  std::vector<std::string> names;
  for (const PresetRow& p : kPresets) names.push_back(p.name);
  return names;
}

std::vector<std::string> SyntheticErrorWorldNames() { return {"realistic", "ideal"}; }

SyntheticErrorOptions SyntheticErrorPreset(const std::string& name, const std::string& world) {
  const std::vector<std::string> worlds = SyntheticErrorWorldNames();
  if (std::find(worlds.begin(), worlds.end(), world) == worlds.end())
    HB_THROW(UnknownNameMessage("synthetic_error world", world, worlds));
  for (const PresetRow& p : kPresets) {
    if (name != p.name) continue;
    SyntheticErrorOptions o;  // the realistic world
    o.preset = p.name;
    o.world = world;
    if (world == "ideal") {
      o.surface_bias = false;
      o.swap_duration_s = 0;
      o.burst_rate = 0;
      o.burst_duration_s = 0;
      o.occluded_logit_drop = 1.5;
      o.failure_logit_drop = 0;
      o.confidence_offset = p.confidence_offset;
      o.confidence_slope = 2;
      o.confidence_noise = 0.5;
    }
    o.epe_px = p.epe_px;
    o.dof = p.dof;
    o.jitter_correlation_s = p.jitter_s;
    o.outlier_rate = p.outlier_rate;
    o.swap_rate = p.swap_rate;
    o.dropout_rate = p.dropout_rate;
    return o;
  }
  HB_THROW(UnknownNameMessage("synthetic_error preset", name, SyntheticErrorPresetNames()));
}

SyntheticErrorOptions SyntheticErrorOptionsFromConfig(const ConfigNode& node) {
  SyntheticErrorOptions options;
  ReadPluginOptions(node, &options);  // the preset hook of Fields() first
  return options;
}

double DefaultSkinRadius(const std::string& keypoint_name) {
  const auto it = SkinRadii().find(keypoint_name);
  return it == SkinRadii().end() ? kNaN : it->second;
}

std::vector<double> DefaultDifficulty(const KeypointSet& keypoints) {
  std::vector<double> d;
  double sum = 0;
  for (const std::string& name : keypoints.names()) {
    d.push_back(RawDifficulty(name));
    sum += d.back();
  }
  for (double& x : d) x *= d.size() / sum;
  return d;
}

ConfigNode SyntheticErrorEffectiveConfig(const SyntheticErrorOptions& options) {
  ConfigNode node = SyntheticErrorOptions::Fields().Dump(options);
  // In the ideal world the keys of a realism factor that is off do not
  // apply: left out, as the first version's options had none of them. (They
  // are off there by default, so the config reads back to the same options;
  // in the realistic world they are on by default and always written.)
  if (options.world != "ideal") return node;
  if (!options.surface_bias) {
    node.Erase("surface_bias");
    node.Erase("skin_radius_scale");
  }
  if (options.swap_duration_s == 0) node.Erase("swap_duration_s");
  if (options.failure_logit_drop == 0) node.Erase("failure_logit_drop");
  if (options.burst_rate == 0) {
    node.Erase("burst_rate");
    node.Erase("burst_duration_s");
    node.Erase("burst_offset_segments");
  }
  return node;
}

void RegisterSyntheticErrorDetector(DetectorRegistry* registry, const std::string& name) {
  registry->Add({name,
                 "ground truth projected through the rig plus a seeded detector error model "
                 "(presets: " +
                     Join(SyntheticErrorPresetNames(), ", ") + ")",
                 [](const ConfigNode& node) -> std::unique_ptr<Detector> {
                   return std::make_unique<SyntheticErrorDetector>(
                       SyntheticErrorOptionsFromConfig(node));
                 },
                 SyntheticErrorOptions::Fields().Describe(),
                 // The effective options are the preset's with the explicit
                 // keys applied: task ids and dumps see the resolved numbers.
                 [](const ConfigNode& node) {
                   return SyntheticErrorEffectiveConfig(SyntheticErrorOptionsFromConfig(node));
                 }});
}

}  // namespace hb
