#include "experiments/model_commands.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <map>
#include <sstream>

#include "core/angles.h"
#include "core/error.h"
#include "core/marker_map.h"
#include "core/options.h"
#include "experiments/yaml_config.h"

namespace hb {

namespace {

std::string Fixed(double value, int digits) {
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << value;
  return os.str();
}

std::string Pad(const std::string& s, size_t width) {
  return s.size() >= width ? s + " " : s + std::string(width - s.size(), ' ');
}

std::string AxisText(const Eigen::Vector3d& a) {
  return "(" + Fixed(a.x(), 3) + ", " + Fixed(a.y(), 3) + ", " + Fixed(a.z(), 3) + ")";
}

// Whether `s` is a plain decimal number: [+-] digits [. digits] [e [+-] digits]
// (at least one mantissa digit; no spaces, hex, inf or nan).
bool IsDecimalNumber(const std::string& s) {
  size_t i = 0, digits = 0;
  const auto is_digit = [&](size_t k) {
    return k < s.size() && std::isdigit(static_cast<unsigned char>(s[k]));
  };
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  for (; is_digit(i); ++i) ++digits;
  if (i < s.size() && s[i] == '.')
    for (++i; is_digit(i); ++i) ++digits;
  if (digits == 0) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    if (!is_digit(i)) return false;
    while (is_digit(i)) ++i;
  }
  return i == s.size();
}

// Splits "name=value"; throws naming the assignment.
std::pair<std::string, double> SplitAssignment(const std::string& text, const std::string& what) {
  const size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
    HB_THROW(what, " '", text, "': expected NAME=VALUE");
  const std::string name = text.substr(0, eq);
  const std::string value_text = text.substr(eq + 1);
  if (!IsDecimalNumber(value_text))
    HB_THROW(what, " '", text, "': '", value_text,
             "' is not a decimal number (e.g. 90, -12.5, 0.05 or 1e-3; hexadecimal, inf, nan "
             "and spaces are not accepted)");
  const double value = std::strtod(value_text.c_str(), nullptr);
  if (!std::isfinite(value))
    HB_THROW(what, " '", text, "': '", value_text, "' is not a finite number");
  return {name, value};
}

// Throws when `name` was assigned before in this list of assignments.
void CheckAssignedOnce(std::map<std::string, std::string>* seen, const std::string& name,
                       const std::string& text, const std::string& what) {
  const auto [it, inserted] = seen->emplace(name, text);
  if (!inserted)
    HB_THROW(what, " '", text, "': '", name, "' is already set by ", what, " '", it->second,
             "'; give each one once");
}

std::string UnitName(const Coordinate& c) {
  return c.unit == CoordinateUnit::kRadian ? "deg" : "m";
}

// A value entered for a coordinate is accepted up to this far outside its
// limits (degrees or metres), for limits that do not convert back to a short
// decimal exactly (150 deg in radians and back is 150.00000000000003 deg).
constexpr double kLimitTolerance = 1e-9;

// Degrees or metres of a joint value (rad or m).
double Display(const KinematicJoint& j, double v) {
  return j.kind == JointKind::kHinge ? RadToDeg(v) : v;
}
std::string JointUnit(const KinematicJoint& j) { return j.kind == JointKind::kHinge ? "deg" : "m"; }

}  // namespace

std::string LimitText(double value) {
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::string text;
  for (int digits = 0; digits <= 17; ++digits) {
    text = Fixed(value, digits);
    if (std::abs(std::strtod(text.c_str(), nullptr) - value) <= kLimitTolerance / 2) break;
  }
  if (text.find_first_not_of("-0.") == std::string::npos) return "0";  // no "-0"
  return text;
}

namespace {

// The least and greatest value of the dependent joint of `k` (rad or m) over
// the driving joint's range: the polynomial's extremes at the ends of the
// range or where its derivative changes sign (found on a fine grid and
// refined by bisection).
std::pair<double, double> CouplingImage(const KinematicModel& model, const JointCoupling& k) {
  const KinematicJoint& dep = model.joints()[k.dependent];
  const auto poly = [&](double d) {
    double v = 0;
    for (int p = 4; p >= 0; --p) v = v * d + k.polycoef[p];
    return dep.reference + v;
  };
  if (k.independent < 0) return {poly(0), poly(0)};
  const KinematicJoint& ind = model.joints()[k.independent];
  const auto slope = [&](double d) {
    double v = 0;
    for (int p = 4; p >= 1; --p) v = v * d + p * k.polycoef[p];
    return v;
  };
  const double lo = ind.lower - ind.reference, hi = ind.upper - ind.reference;
  std::vector<double> at = {lo, hi};
  constexpr int kSteps = 4096;
  for (int i = 0; i < kSteps; ++i) {
    double a = lo + (hi - lo) * i / kSteps, b = lo + (hi - lo) * (i + 1) / kSteps;
    if ((slope(a) > 0) == (slope(b) > 0)) continue;
    for (int it = 0; it < 60; ++it) {
      const double m = 0.5 * (a + b);
      if ((slope(m) > 0) == (slope(a) > 0)) {
        a = m;
      } else {
        b = m;
      }
    }
    at.push_back(0.5 * (a + b));
  }
  double vmin = INFINITY, vmax = -INFINITY;
  for (double d : at) {
    vmin = std::min(vmin, poly(d));
    vmax = std::max(vmax, poly(d));
  }
  return {vmin, vmax};
}

}  // namespace

std::vector<std::string> CouplingRangeProblems(const KinematicModel& model) {
  std::vector<std::string> problems;
  for (const JointCoupling& k : model.couplings()) {
    const KinematicJoint& dep = model.joints()[k.dependent];
    if (!dep.limited) continue;
    if (k.independent >= 0 && !model.joints()[k.independent].limited) continue;
    const auto [vmin, vmax] = CouplingImage(model, k);
    const double tol = kLimitTolerance * (dep.kind == JointKind::kHinge ? kRadiansPerDegree : 1);
    if (vmin >= dep.lower - tol && vmax <= dep.upper + tol) continue;
    const auto range = [&](const KinematicJoint& j, double a, double b) {
      return StrCat("[", LimitText(Display(j, a)), ", ", LimitText(Display(j, b)), "] ",
                    JointUnit(j));
    };
    std::string over = "(a constant)";
    if (k.independent >= 0) {
      const KinematicJoint& ind = model.joints()[k.independent];
      over = StrCat("over the range ", range(ind, ind.lower, ind.upper), " of '", ind.name, "'");
    }
    problems.push_back(StrCat("model '", model.source(), "': joint '", dep.name, "' has range ",
                              range(dep, dep.lower, dep.upper), " but its joint equality '", k.name,
                              "' moves it through ", range(dep, vmin, vmax), " ", over,
                              ": widen the range to cover that, or change the coupling"));
  }
  return problems;
}

std::string DefaultMarkerMapPath(const std::string& mjcf_path) {
  const std::string ext = ".xml";
  if (mjcf_path.size() > ext.size() &&
      mjcf_path.compare(mjcf_path.size() - ext.size(), ext.size(), ext) == 0)
    return mjcf_path.substr(0, mjcf_path.size() - ext.size()) + ".map.yaml";
  return mjcf_path + ".map.yaml";
}

KinematicModel LoadKinematicModel(const std::string& mjcf_path, const std::string& map_path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(mjcf_path, ec))
    HB_THROW("model '", mjcf_path,
             "': ", std::filesystem::exists(mjcf_path, ec) ? "is not a file" : "no such file",
             " (expected an MJCF .xml model)");
  const std::string map_file = map_path.empty() ? DefaultMarkerMapPath(mjcf_path) : map_path;
  if (map_path.empty() && !std::filesystem::exists(map_file))
    HB_THROW("model '", mjcf_path, "': no marker map given and the default '", map_file,
             "' does not exist (pass one with --map)");
  const MarkerMap map = MarkerMap::FromConfig(LoadYamlFile(map_file));
  return KinematicModel::Load(mjcf_path, map);
}

void ModelInfo(const std::string& mjcf_path, const std::string& map_path, std::ostream& out) {
  const KinematicModel model = LoadKinematicModel(mjcf_path, map_path);
  int dependent = 0;
  for (const KinematicJoint& j : model.joints()) dependent += j.coordinate < 0 ? 1 : 0;
  out << "model " << model.name() << " (" << mjcf_path << ")\n"
      << model.num_coordinates() << " coordinates, " << dependent << " dependent joints, "
      << model.num_bodies() - 1 << " bodies, " << model.num_scales() << " scale groups, "
      << model.num_markers() << " markers\n\n";

  out << "Coordinates (angles in degrees, translations in metres; axes in the body frame)\n";
  out << Pad("#", 4) << Pad("name", 28) << Pad("kind", 7) << Pad("body", 19)
      << Pad("axis", 26) << Pad("lower", 9) << Pad("upper", 9) << "unit\n";
  for (int i = 0; i < model.num_coordinates(); ++i) {
    const Coordinate& c = model.coordinates()[i];
    const KinematicJoint& j = model.joints()[c.joint];
    const bool scalar = j.kind == JointKind::kHinge || j.kind == JointKind::kSlide;
    out << Pad(std::to_string(i), 4) << Pad(c.name, 28) << Pad(JointKindName(j.kind), 7)
        << Pad(model.bodies()[j.body].name, 19) << Pad(scalar ? AxisText(j.axis) : "-", 26)
        << Pad(c.limited ? LimitText(c.lower_display()) : "-", 9)
        << Pad(c.limited ? LimitText(c.upper_display()) : "-", 9) << UnitName(c) << "\n";
  }
  if (!model.couplings().empty()) {
    out << "\nDependent joints (MuJoCo joint equality: q - ref = a0 + a1 d + ... + a4 d^4, "
           "d = independent - ref)\n";
    out << Pad("joint", 22) << Pad("body", 19) << Pad("axis", 26) << Pad("lower", 9)
        << Pad("upper", 9) << Pad("follows", 22) << "polycoef\n";
    for (const JointCoupling& k : model.couplings()) {
      const KinematicJoint& j = model.joints()[k.dependent];
      std::string coef;
      for (double a : k.polycoef) coef += (coef.empty() ? "" : " ") + Fixed(a, 4);
      out << Pad(j.name, 22) << Pad(model.bodies()[j.body].name, 19) << Pad(AxisText(j.axis), 26)
          << Pad(j.limited ? LimitText(Display(j, j.lower)) : "-", 9)
          << Pad(j.limited ? LimitText(Display(j, j.upper)) : "-", 9)
          << Pad(k.independent >= 0 ? model.joints()[k.independent].name : "(constant)", 22) << coef
          << "  (" << k.name << ")\n";
    }
  }
  const std::vector<std::string> problems = CouplingRangeProblems(model);
  if (!problems.empty()) {
    out << "\nWarnings\n";
    for (const std::string& p : problems) out << "  " << p << "\n";
  }
  out << "\nScale groups (scale the offsets of these bodies' children and their sites)\n";
  for (const ScaleGroup& g : model.scale_groups()) {
    std::vector<std::string> names;
    for (int b : g.bodies) names.push_back(model.bodies()[b].name);
    out << "  " << Pad(g.name, 10) << Join(names, ", ") << "\n";
  }
  out << "\nMarkers\n" << Pad("#", 4) << Pad("keypoint", 16) << Pad("site", 16)
      << Pad("body", 19) << "coordinates moving it\n";
  for (int m = 0; m < model.num_markers(); ++m) {
    const KinematicMarker& k = model.markers()[m];
    out << Pad(std::to_string(m), 4) << Pad(k.keypoint, 16) << Pad(k.site, 16)
        << Pad(model.bodies()[k.body].name, 19) << k.coordinates.size() << "\n";
  }
  out << "\nSegment lengths (mm: body origin from its parent's origin; site from its body's origin)\n";
  for (int b = 1; b < model.num_bodies(); ++b) {
    const KinematicBody& body = model.bodies()[b];
    if (body.parent <= 0) continue;
    out << "  " << Pad(model.bodies()[body.parent].name + " -> " + body.name, 40)
        << Fixed(body.pos.norm() * 1000, 1) << "\n";
  }
  for (const KinematicMarker& k : model.markers()) {
    if (k.pos.norm() == 0) continue;
    out << "  " << Pad(model.bodies()[k.body].name + " -> site " + k.site, 40)
        << Fixed(k.pos.norm() * 1000, 1) << "\n";
  }
}

Eigen::VectorXd ParsePoseAssignments(const KinematicModel& model,
                                     const std::vector<std::string>& assignments) {
  Eigen::VectorXd q = model.NeutralCoordinates();
  std::map<std::string, std::string> seen;
  for (const std::string& text : assignments) {
    const auto [name, value] = SplitAssignment(text, "--set");
    CheckAssignedOnce(&seen, name, text, "--set");
    int index = -1;
    for (int i = 0; i < model.num_coordinates(); ++i)
      if (model.coordinates()[i].name == name) index = i;
    if (index < 0) {
      for (const JointCoupling& k : model.couplings())
        if (model.joints()[k.dependent].name == name)
          HB_THROW("--set '", text, "': joint '", name, "' is dependent: it follows '",
                   k.independent >= 0 ? model.joints()[k.independent].name : "(constant)",
                   "' through joint equality '", k.name, "'; set that coordinate instead");
      HB_THROW("--set '", text, "': ",
               UnknownNameMessage("coordinate", name, model.CoordinateNames()));
    }
    const Coordinate& c = model.coordinates()[index];
    if (c.limited && (value < c.lower_display() - kLimitTolerance ||
                      value > c.upper_display() + kLimitTolerance))
      HB_THROW("--set '", text, "': ", FormatDouble(value), " ", UnitName(c),
               " is outside the range of '", name, "': ", LimitText(c.lower_display()), " .. ",
               LimitText(c.upper_display()), " ", UnitName(c));
    q[index] = c.unit == CoordinateUnit::kRadian ? DegToRad(value) : value;
  }
  return q;
}

Eigen::VectorXd ParseScaleAssignments(const KinematicModel& model,
                                      const std::vector<std::string>& assignments) {
  Eigen::VectorXd s = model.UnitScales();
  std::vector<std::string> names;
  for (const ScaleGroup& g : model.scale_groups()) names.push_back(g.name);
  std::map<std::string, std::string> seen;
  for (const std::string& text : assignments) {
    const auto [name, value] = SplitAssignment(text, "--scale");
    CheckAssignedOnce(&seen, name, text, "--scale");
    int index = -1;
    for (int g = 0; g < model.num_scales(); ++g)
      if (names[g] == name) index = g;
    if (index < 0) HB_THROW("--scale '", text, "': ", UnknownNameMessage("scale group", name, names));
    if (value <= 0) HB_THROW("--scale '", text, "': scales must be > 0");
    s[index] = value;
  }
  return s;
}

void ModelPose(const std::string& mjcf_path, const std::string& map_path,
               const std::vector<std::string>& assignments,
               const std::vector<std::string>& scale_assignments, std::ostream& out) {
  const KinematicModel model = LoadKinematicModel(mjcf_path, map_path);
  const Eigen::VectorXd q = ParsePoseAssignments(model, assignments);
  const Eigen::VectorXd s = ParseScaleAssignments(model, scale_assignments);
  const MarkerPoints x = model.Markers(q, s);
  out << "Marker positions in world (m)\n" << Pad("keypoint", 16) << Pad("x", 11) << Pad("y", 11)
      << "z\n";
  for (int m = 0; m < model.num_markers(); ++m)
    out << Pad(model.markers()[m].keypoint, 16) << Pad(Fixed(x(m, 0), 5), 11)
        << Pad(Fixed(x(m, 1), 5), 11) << Fixed(x(m, 2), 5) << "\n";
}

}  // namespace hb
