#include "synthetic/generator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "core/angles.h"
#include "core/error.h"
#include "core/options.h"

namespace hb {
namespace {

std::string WhereOf(const SourceMark& mark, const std::string& source) {
  return mark.file.empty() && mark.line == 0 ? "generator map " + source : mark.ToString();
}

void CheckKeys(const ConfigNode& node, const std::string& context,
               const std::vector<std::string>& known) {
  for (const ConfigEntry& e : node.entries())
    if (std::find(known.begin(), known.end(), e.key) == known.end())
      ThrowUnknownKey(e.key_mark.ToString(), context, e.key, known);
}

const ConfigNode& Require(const ConfigNode& node, const std::string& key,
                          const std::string& context) {
  const ConfigNode* n = node.Find(key);
  if (n == nullptr) HB_THROW(node.Where(), ": ", context, " has no '", key, "' key");
  return *n;
}

Eigen::Vector3d ParseVector3(const ConfigNode& node, const std::string& key) {
  if (!node.IsSequence() || node.items().size() != 3)
    HB_THROW(node.Where(), ": ", key, " must be a list of 3 numbers");
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k) v[k] = ParseDouble(node.items()[k], key);
  return v;
}

GeneratorCoordinate ParseCoordinate(const ConfigEntry& e) {
  GeneratorCoordinate c;
  c.coordinate = e.key;
  c.mark = e.key_mark;
  const std::string what = "coordinates." + e.key;
  if (e.value.IsScalar()) {
    const std::string& v = e.value.scalar();
    if (v.empty()) HB_THROW(e.value.Where(), ": ", what, " is empty (a joint name or none)");
    c.joint = v == "none" ? "" : v;
    return c;
  }
  if (!e.value.IsMap())
    HB_THROW(e.value.Where(), ": ", what,
             " must be a joint name, none, or a map {joint, sign, scale, offset_deg}");
  CheckKeys(e.value, what, {"joint", "sign", "scale", "offset_deg", "also"});
  c.joint = ParseString(Require(e.value, "joint", what), what + ".joint");
  if (c.joint == "none") c.joint.clear();
  if (const ConfigNode* s = e.value.Find("sign")) {
    c.sign = ParseDouble(*s, what + ".sign");
    if (c.sign != 1 && c.sign != -1)
      HB_THROW(s->Where(), ": ", what, ".sign = ", FormatDouble(c.sign),
               ". Violated constraint: sign is 1 or -1");
  }
  if (const ConfigNode* s = e.value.Find("scale")) {
    c.scale = ParseDouble(*s, what + ".scale");
    if (!(c.scale > 0) || !std::isfinite(c.scale))
      HB_THROW(s->Where(), ": ", what, ".scale = ", FormatDouble(c.scale),
               ". Violated constraint: scale > 0");
  }
  if (const ConfigNode* s = e.value.Find("offset_deg")) {
    c.offset_deg = ParseDouble(*s, what + ".offset_deg");
    if (!std::isfinite(c.offset_deg) || std::abs(c.offset_deg) > 360)
      HB_THROW(s->Where(), ": ", what, ".offset_deg = ", FormatDouble(c.offset_deg),
               ". Violated constraint: |offset_deg| <= 360");
  }
  if (const ConfigNode* also = e.value.Find("also")) {
    if (!also->IsSequence() || also->items().empty())
      HB_THROW(also->Where(), ": ", what, ".also must be a non-empty list of {joint, sign, scale}");
    for (const ConfigNode& item : also->items()) {
      const std::string w = what + ".also";
      if (!item.IsMap()) HB_THROW(item.Where(), ": ", w, " entries are maps {joint, sign, scale}");
      CheckKeys(item, w, {"joint", "sign", "scale"});
      GeneratorAlso a;
      a.joint = ParseString(Require(item, "joint", w), w + ".joint");
      if (const ConfigNode* s = item.Find("sign")) {
        a.sign = ParseDouble(*s, w + ".sign");
        if (a.sign != 1 && a.sign != -1)
          HB_THROW(s->Where(), ": ", w, ".sign = ", FormatDouble(a.sign),
                   ". Violated constraint: sign is 1 or -1");
      }
      if (const ConfigNode* s = item.Find("scale")) {
        a.scale = ParseDouble(*s, w + ".scale");
        if (!(a.scale > 0) || !std::isfinite(a.scale))
          HB_THROW(s->Where(), ": ", w, ".scale = ", FormatDouble(a.scale),
                   ". Violated constraint: scale > 0");
      }
      c.also.push_back(a);
    }
  }
  if (c.joint.empty() && (e.value.Find("sign") || e.value.Find("scale") ||
                          e.value.Find("offset_deg") || e.value.Find("also")))
    HB_THROW(e.value.Where(), ": ", what, ": sign, scale, offset_deg and also need a joint (not none)");
  return c;
}

// Stages of Generator::Load.

// The map's coordinate lines by fit coordinate name: each names a coordinate
// of the fit model, and none twice.
std::map<std::string, const GeneratorCoordinate*> CoordinateLines(
    const GeneratorMap& map, const KinematicModel& fit, const std::vector<std::string>& fit_names) {
  std::map<std::string, const GeneratorCoordinate*> lines;
  for (const GeneratorCoordinate& c : map.coordinates) {
    const std::string where = WhereOf(c.mark, map.source);
    if (std::find(fit_names.begin(), fit_names.end(), c.coordinate) == fit_names.end())
      HB_THROW(where, ": ", UnknownNameMessage("coordinate of the fit model '" + fit.source() + "'",
                                               c.coordinate, fit_names));
    if (!lines.emplace(c.coordinate, &c).second)
      HB_THROW(where, ": coordinate '", c.coordinate, "' is mapped twice");
  }
  return lines;
}

// A's independent hinge `name` (named by the line of fit coordinate
// `coordinate` at `where`), as its coordinate index.
int GeneratorJointCoordinate(const KinematicModel& a, const std::string& name,
                             const std::string& coordinate, const std::string& where,
                             const std::string& mjcf_path) {
  int ja = -1;
  for (int j = 0; j < a.num_joints(); ++j)
    if (a.joints()[j].name == name) ja = j;
  if (ja < 0) {
    std::vector<std::string> known;
    for (const KinematicJoint& j : a.joints())
      if (j.coordinate >= 0) known.push_back(j.name);
    HB_THROW(where, ": coordinate '", coordinate, "': ",
             UnknownNameMessage("joint of generator '" + mjcf_path + "'", name, known));
  }
  const KinematicJoint& joint = a.joints()[ja];
  if (joint.coordinate < 0)
    HB_THROW(where, ": coordinate '", coordinate, "': joint '", name, "' of generator '",
             mjcf_path, "' is dependent (it follows a coupling); map an independent joint");
  if (joint.kind != JointKind::kHinge)
    HB_THROW(where, ": coordinate '", coordinate, "': joint '", name, "' of generator '",
             mjcf_path, "' is not a hinge");
  return joint.coordinate;
}

// Scale groups: for each of A's groups, the fit model's group of that name
// (A has every fit group, or none: the generator is not scaled).
std::vector<int> ScaleFromFit(const KinematicModel& a, const KinematicModel& fit,
                              const std::string& src) {
  std::vector<int> scale_from_fit;
  const std::vector<ScaleGroup>& fit_groups = fit.scale_groups();
  for (const ScaleGroup& ga : a.scale_groups()) {
    int k = -1;
    for (size_t i = 0; i < fit_groups.size(); ++i)
      if (fit_groups[i].name == ga.name) k = static_cast<int>(i);
    if (k < 0) {
      std::vector<std::string> known;
      for (const ScaleGroup& s : fit_groups) known.push_back(s.name);
      HB_THROW("generator map ", src, ": marker_map.scale_groups: ",
               UnknownNameMessage("scale group of the fit model", ga.name, known));
    }
    scale_from_fit.push_back(k);
  }
  if (!a.scale_groups().empty())
    for (const ScaleGroup& s : fit_groups) {
      bool found = false;
      for (const ScaleGroup& ga : a.scale_groups()) found = found || ga.name == s.name;
      if (!found)
        HB_THROW("generator map ", src, ": marker_map.scale_groups lacks the fit model's group '",
                 s.name, "' (list every group, or none to leave the generator unscaled)");
    }
  return scale_from_fit;
}

// The index of base.body in A, checked to be fixed in A's world (no joint on
// its path to the world body).
int FixedBaseBody(const KinematicModel& a, const GeneratorMap& map, const std::string& mjcf_path) {
  const std::string& src = map.source;
  int base = -1;
  for (int b = 0; b < a.num_bodies(); ++b)
    if (a.bodies()[b].name == map.base_body) base = b;
  if (base < 0) {
    std::vector<std::string> known;
    for (const KinematicBody& b : a.bodies()) known.push_back(b.name);
    HB_THROW("generator map ", src, ": base.body: ",
             UnknownNameMessage("body of generator '" + mjcf_path + "'", map.base_body, known));
  }
  for (int b = base; b > 0; b = a.bodies()[b].parent)
    if (a.bodies()[b].num_joints > 0)
      HB_THROW("generator map ", src, ": base.body '", map.base_body, "' moves in generator '",
               mjcf_path, "' (body '", a.bodies()[b].name, "' has joint '",
               a.joints()[a.bodies()[b].first_joint].name,
               "'); the base must be fixed in the generator's world");
  return base;
}

// Translation: the shift (in the fit root frame) that makes the align
// keypoints' means coincide at the reference poses; `generator_markers` are
// A's markers at its neutral pose, `root_first` the fit's root coordinate.
Eigen::Vector3d AlignTranslation(const KinematicModel& fit, const GeneratorMap& map,
                                 int root_first, const Eigen::Isometry3d& root_from_world,
                                 const MarkerPoints& generator_markers) {
  KinematicsResult rf;
  fit.Evaluate(fit.NeutralCoordinates(), fit.UnitScales(), fit.ZeroOffsets(), false, &rf);
  Eigen::Isometry3d world_from_root = Eigen::Isometry3d::Identity();
  if (root_first >= 0) {
    const int root_body = fit.joints()[fit.coordinates()[root_first].joint].body;
    world_from_root.linear() = rf.frames.bodies[root_body].rotation;
    world_from_root.translation() = rf.frames.bodies[root_body].position;
  }
  Eigen::Vector3d fit_mean = Eigen::Vector3d::Zero(), gen_mean = Eigen::Vector3d::Zero();
  const std::vector<std::string> names = fit.KeypointNames();
  for (const std::string& k : map.align) {
    const auto it = std::find(names.begin(), names.end(), k);
    if (it == names.end())
      HB_THROW("generator map ", map.source, ": base.align: ",
               UnknownNameMessage("keypoint", k, names));
    const int j = static_cast<int>(it - names.begin());
    fit_mean += world_from_root.inverse() * Eigen::Vector3d(rf.markers.row(j).transpose());
    gen_mean += root_from_world * Eigen::Vector3d(generator_markers.row(j).transpose());
  }
  const double n = static_cast<double>(map.align.size());
  return (fit_mean - gen_mean) / n;
}

}  // namespace

GeneratorMap GeneratorMap::FromConfig(const ConfigNode& node) {
  GeneratorMap map;
  map.source = node.mark().file.empty() ? "<config>" : node.mark().file;
  if (!node.IsMap())
    HB_THROW(node.Where(), ": a generator map must be a map with keys marker_map, coordinates, "
             "base, occlusion_geom_groups; got ", ConfigNode::KindName(node.kind()));
  CheckKeys(node, "generator map", {"marker_map", "coordinates", "base", "occlusion_geom_groups"});
  map.markers = MarkerMap::FromConfig(Require(node, "marker_map", "the generator map"));

  const ConfigNode& coords = Require(node, "coordinates", "the generator map");
  if (!coords.IsMap() || coords.entries().empty())
    HB_THROW(coords.Where(), ": 'coordinates' must be a non-empty map fit coordinate -> joint");
  for (const ConfigEntry& e : coords.entries()) map.coordinates.push_back(ParseCoordinate(e));

  const ConfigNode& base = Require(node, "base", "the generator map");
  if (!base.IsMap()) HB_THROW(base.Where(), ": 'base' must be a map {body, axes_in_root, align}");
  CheckKeys(base, "base", {"body", "axes_in_root", "align"});
  map.base_body = ParseString(Require(base, "body", "base"), "base.body");
  if (map.base_body.empty()) HB_THROW(base.Where(), ": base.body is empty");
  if (const ConfigNode* axes = base.Find("axes_in_root")) {
    if (!axes->IsMap()) HB_THROW(axes->Where(), ": base.axes_in_root must be a map {x, y, z}");
    CheckKeys(*axes, "base.axes_in_root", {"x", "y", "z"});
    const char* names[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k)
      map.root_from_base.col(k) = ParseVector3(Require(*axes, names[k], "base.axes_in_root"),
                                               std::string("base.axes_in_root.") + names[k]);
    const Eigen::Matrix3d& R = map.root_from_base;
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
        R.determinant() < 0)
      HB_THROW(axes->Where(), ": base.axes_in_root. Violated constraint: x, y, z are unit, "
               "mutually perpendicular and right-handed (to 1e-6)");
  }
  if (const ConfigNode* align = base.Find("align")) {
    if (!align->IsSequence() || align->items().empty())
      HB_THROW(align->Where(), ": base.align must be a non-empty list of keypoint names");
    for (const ConfigNode& item : align->items())
      map.align.push_back(ParseString(item, "base.align"));
  }
  if (const ConfigNode* groups = node.Find("occlusion_geom_groups")) {
    if (!groups->IsSequence())
      HB_THROW(groups->Where(), ": occlusion_geom_groups must be a list of geom groups 0..5");
    map.occlusion_geom_groups.clear();
    for (const ConfigNode& item : groups->items()) {
      const int64_t g = ParseInt(item, "occlusion_geom_groups");
      if (g < 0 || g > 5)
        HB_THROW(item.Where(), ": occlusion_geom_groups entry ", g,
                 ". Violated constraint: a MuJoCo geom group 0..5");
      map.occlusion_geom_groups.push_back(static_cast<int>(g));
    }
  }
  return map;
}

Generator Generator::Load(const std::string& mjcf_path, const GeneratorMap& map,
                          const KinematicModel& fit) {
  Generator g;
  g.map_ = map;
  g.source_ = mjcf_path;
  const std::string& src = map.source;
  g.model_ = std::make_shared<const KinematicModel>(KinematicModel::Load(mjcf_path, map.markers));
  const KinematicModel& a = *g.model_;

  // Keypoints: the fit model's, in its order.
  if (a.KeypointNames() != fit.KeypointNames())
    HB_THROW("generator map ", src, ": its keypoints (", Join(a.KeypointNames(), ", "),
             ") are not the fit model's (", Join(fit.KeypointNames(), ", "), ") in order");

  // Coordinates.
  g.fit_num_coordinates_ = fit.num_coordinates();
  g.fit_names_ = fit.CoordinateNames();
  g.terms_.assign(fit.num_coordinates(), Term{});
  const std::map<std::string, const GeneratorCoordinate*> lines =
      CoordinateLines(map, fit, g.fit_names_);
  std::set<int> used;
  for (int q = 0; q < fit.num_coordinates(); ++q) {
    const Coordinate& fc = fit.coordinates()[q];
    const bool root = fc.kind == CoordinateKind::kFreePosition || fc.kind == CoordinateKind::kFreeRotation;
    const auto line = lines.find(fc.name);
    if (root) {
      if (line != lines.end())
        HB_THROW(WhereOf(line->second->mark, src), ": coordinate '", fc.name,
                 "' is the fit model's free root joint, which places base.body: it takes no line");
      if (fc.component == 0) {
        if (g.root_first_ >= 0)
          HB_THROW("fit model '", fit.source(), "' has more than one free joint; a generator "
                   "places its base on the one root");
        g.root_first_ = q;
      }
      continue;
    }
    if (line == lines.end())
      HB_THROW("generator map ", src, ": coordinate '", fc.name, "' of the fit model '",
               fit.source(), "' has no line (write '", fc.name,
               ": none' if the generator lacks the motion)");
    const GeneratorCoordinate& c = *line->second;
    if (c.joint.empty()) continue;
    const std::string where = WhereOf(c.mark, src);
    Term& t = g.terms_[q];
    t.generator = GeneratorJointCoordinate(a, c.joint, fc.name, where, mjcf_path);
    if (!used.insert(t.generator).second)
      HB_THROW(where, ": joint '", c.joint, "' of the generator is mapped from two coordinates "
               "(a joint that sums several coordinates takes the others through 'also')");
    t.sign = c.sign;
    t.scale = c.scale;
    t.offset = DegToRad(c.offset_deg);
    for (const GeneratorAlso& extra : c.also) {
      const int k = GeneratorJointCoordinate(a, extra.joint, fc.name, where, mjcf_path);
      if (k == t.generator)
        HB_THROW(where, ": coordinate '", fc.name, "': also names its own joint '", extra.joint, "'");
      t.also.emplace_back(k, extra.sign * extra.scale);
    }
  }

  // Scale groups: the fit model's names (or none: the generator is not scaled).
  g.scale_from_fit_ = ScaleFromFit(a, fit, src);

  // Base: a body fixed in A's world.
  const int base = FixedBaseBody(a, map, mjcf_path);
  KinematicsResult ra;
  a.Evaluate(a.NeutralCoordinates(), a.UnitScales(), a.ZeroOffsets(), false, &ra);
  Eigen::Isometry3d world_from_base = Eigen::Isometry3d::Identity();
  world_from_base.linear() = ra.frames.bodies[base].rotation;
  world_from_base.translation() = ra.frames.bodies[base].position;
  Eigen::Isometry3d root_from_base = Eigen::Isometry3d::Identity();
  root_from_base.linear() = map.root_from_base;
  g.root_from_world_ = root_from_base * world_from_base.inverse();

  // Translation: the align keypoints' means coincide at the reference poses.
  if (!map.align.empty())
    g.root_from_world_.pretranslate(
        AlignTranslation(fit, map, g.root_first_, g.root_from_world_, ra.markers));
  return g;
}

Generator Generator::WithModel(std::shared_ptr<const KinematicModel> varied) const {
  HB_CHECK(varied != nullptr);
  if (varied->CoordinateNames() != model_->CoordinateNames() ||
      varied->KeypointNames() != model_->KeypointNames())
    HB_THROW("Generator::WithModel: model '", varied->source(),
             "' does not have the generator's coordinates and keypoints");
  Generator g = *this;
  g.model_ = std::move(varied);
  return g;
}

std::vector<double> Generator::GeneratorScales(const std::vector<double>& fit_scales) const {
  std::vector<double> out;
  for (int k : scale_from_fit_) {
    if (k >= static_cast<int>(fit_scales.size()))
      HB_THROW("Generator: ", fit_scales.size(), " scales given, the fit model's ",
               "groups expected");
    out.push_back(fit_scales[k]);
  }
  return out;
}

Generator::Frames Generator::Generate(const std::vector<double>& values, int T,
                                      const std::vector<double>& scales,
                                      const MarkerPoints& offsets) const {
  const KinematicModel& a = *model_;
  const int Q = fit_num_coordinates_, QA = a.num_coordinates(), J = a.num_markers();
  if (T < 0 || values.size() != static_cast<size_t>(T) * Q)
    HB_THROW("Generator::Generate: ", values.size(), " values for ", T, " frames of ", Q,
             " coordinates");
  Frames out;
  out.coordinates.assign(values.size(), 0.0);
  out.generator_values.assign(static_cast<size_t>(T) * QA, 0.0);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> qa(T, QA);
  const Eigen::VectorXd neutral = a.NeutralCoordinates();
  std::vector<int> clamped(Q, 0);
  std::vector<double> excess(Q, 0.0);
  std::vector<double> own(QA), others(QA);
  for (int t = 0; t < T; ++t) {
    qa.row(t) = neutral.transpose();
    // Each joint of A: its own coordinate's term plus the `also` terms.
    std::fill(own.begin(), own.end(), 0.0);
    std::fill(others.begin(), others.end(), 0.0);
    for (int q = 0; q < Q; ++q) {
      const Term& term = terms_[q];
      if (term.generator < 0) continue;
      const double v = values[static_cast<size_t>(t) * Q + q];
      own[term.generator] = term.offset + term.sign * term.scale * v;
      for (const auto& [k, factor] : term.also) others[k] += factor * v;
    }
    for (int q = 0; q < Q; ++q) {
      const double v = values[static_cast<size_t>(t) * Q + q];
      double& realised = out.coordinates[static_cast<size_t>(t) * Q + q];
      const Term& term = terms_[q];
      if (term.generator < 0) {
        const bool root = root_first_ >= 0 && q >= root_first_ && q < root_first_ + 6;
        realised = root ? v : std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      const int k = term.generator;
      const Coordinate& c = a.coordinates()[k];
      double x = own[k] + others[k];
      if (c.limited && (x < c.lower || x > c.upper)) {
        const double e = x < c.lower ? c.lower - x : x - c.upper;
        ++clamped[q];
        excess[q] = std::max(excess[q], e);
        x = std::clamp(x, c.lower, c.upper);
      }
      qa(t, k) = x;
      realised = (x - others[k] - term.offset) / (term.sign * term.scale);
    }
    for (int k = 0; k < QA; ++k) out.generator_values[static_cast<size_t>(t) * QA + k] = qa(t, k);
  }
  for (int q = 0; q < Q; ++q)
    if (clamped[q] > 0)
      out.warnings.push_back(StrCat(
          "generator '", source_, "': coordinate '", fit_names_[q], "' (joint '",
          a.coordinates()[terms_[q].generator].name, "') clamped into the generator's range in ",
          clamped[q], " of ", T, " frames, by up to ", FormatDouble(std::round(RadToDeg(excess[q]) * 10) / 10),
          " deg"));

  const std::vector<double> gs = GeneratorScales(scales);
  const Eigen::VectorXd sa = Eigen::Map<const Eigen::VectorXd>(gs.data(), gs.size());
  const MarkerPoints local = a.MarkersBatch(qa, sa, offsets.rows() ? offsets : a.ZeroOffsets());

  out.markers.resize(static_cast<Eigen::Index>(T) * J, 3);
  out.world_from_generator_world.resize(T);
  for (int t = 0; t < T; ++t) {
    Eigen::Isometry3d world_from_root = Eigen::Isometry3d::Identity();
    if (root_first_ >= 0) {
      const double* r = &values[static_cast<size_t>(t) * Q + root_first_];
      const Eigen::Vector3d rv(r[3], r[4], r[5]);
      const double angle = rv.norm();
      if (angle > 0) world_from_root.linear() = Eigen::AngleAxisd(angle, rv / angle).toRotationMatrix();
      world_from_root.translation() = Eigen::Vector3d(r[0], r[1], r[2]);
    }
    const Eigen::Isometry3d w = world_from_root * root_from_world_;
    out.world_from_generator_world[t] = w;
    for (int j = 0; j < J; ++j) {
      const Eigen::Index row = static_cast<Eigen::Index>(t) * J + j;
      out.markers.row(row) = (w * Eigen::Vector3d(local.row(row).transpose())).transpose();
    }
  }
  return out;
}

}  // namespace hb
