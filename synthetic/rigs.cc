#include "synthetic/rigs.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/angles.h"
#include "core/error.h"
#include "core/random.h"

namespace hb {

namespace {

// Sony IMX265 (FLIR BlackFly S BFS-PGE-31S4C): 2048x1536, 3.45 um pixels.
constexpr double kPixelPitchMm = 0.00345;
constexpr int kFlirWidth = 2048;
constexpr int kFlirHeight = 1536;

// One camera of flir8, placed relative to the target: azimuth of the camera
// seen from the target (0 = +x, in front of the subject; 90 = subject's
// left), horizontal distance, height above the floor for the default target
// z = 0.75 m, lens focal length, and
// OPENCV8 distortion (k1, k2, p1, p2, k3, k4, k5, k6).
struct FlirCamera {
  double azimuth_deg;
  double distance_m;
  double height_m;
  double focal_mm;
  double distortion[8];
};

// Barrel distortion of plausible magnitude for C-mount machine-vision lenses
// on a 1/1.8" sensor (about -4.5% at the image corner for 6 mm, -2% for 8 mm):
// the 6 mm fixed lens, and the 4.4-11 mm variable-focus lens at its settings.
// The rational terms (k4..k6) are small: OPENCV5 truncation changes little.
constexpr double kLens6mm[8] = {-0.118, 0.092, 0.0004, -0.0003, -0.014, 0.012, -0.004, 0.0008};
constexpr double kLensVar[8] = {-0.082, 0.051, -0.0002, 0.0005, -0.006, 0.008, -0.002, 0.0004};

// Azimuths avoid the sector behind the hand where the subject's own body sits
// (about 145 deg seen from the target), except camera 7, which looks down
// over the shoulder from above. Heights from knee level to ceiling mounts.
const FlirCamera kFlir8[8] = {
    {-165, 1.7, 1.85, 6.0, {}}, {-120, 2.2, 1.20, 8.0, {}}, {-75, 1.8, 0.45, 6.0, {}},
    {-30, 2.3, 1.60, 9.0, {}},  {15, 1.6, 1.05, 6.0, {}},   {55, 2.1, 2.10, 7.5, {}},
    {95, 1.5, 0.60, 5.5, {}},   {150, 0.9, 2.30, 6.0, {}},
};

std::string LensNameOrDefault(const std::string& lens_model, const char* preset_default) {
  return lens_model.empty() ? std::string(preset_default) : lens_model;
}

// Intrinsics for `lens` from a pinhole core and up to 8 OpenCV distortions;
// throws for lens models these presets cannot fill.
std::vector<double> MakeIntrinsics(const LensModel& lens, double fx, double fy, double cx,
                                   double cy, const double* distortion, int num_distortion) {
  const std::string name = lens.Name();
  const bool core_only = name == "LENSMODEL_PINHOLE" || name == "LENSMODEL_STEREOGRAPHIC";
  if (!core_only && !lens.IsOpenCv())
    HB_THROW("RigPresetOptions::lens_model = '", name,
             "' is not supported by the rig presets; use one of PINHOLE, STEREOGRAPHIC, "
             "OPENCV4, OPENCV5, OPENCV8, OPENCV12");
  std::vector<double> intrinsics = {fx, fy, cx, cy};
  const int n = lens.NumParams() - 4;
  for (int i = 0; i < n; ++i) intrinsics.push_back(i < num_distortion ? distortion[i] : 0.0);
  return intrinsics;
}

std::string CameraName(int i) { return "cam" + std::to_string(i); }

SyntheticRig MakeFlir8(const RigPresetOptions& o, const Eigen::Vector3d& target) {
  // Ring-only options must stay at their defaults: silently ignoring them
  // would hide a typo'd preset.
  const RigPresetOptions d;
  auto reject = [&](bool differs, const char* field, const std::string& value) {
    if (differs)
      HB_THROW("RigPresetOptions::", field, " = ", value, ": preset flir8 has fixed cameras (",
               "8 of 2048x1536 px with 5.5-9 mm lenses); ", field,
               " applies to preset ring only");
  };
  reject(o.num_cameras != d.num_cameras, "num_cameras", std::to_string(o.num_cameras));
  reject(o.radius_m != d.radius_m, "radius_m", FormatDouble(o.radius_m));
  reject(o.height_m != d.height_m, "height_m", FormatDouble(o.height_m));
  reject(o.width != d.width, "width", std::to_string(o.width));
  reject(o.height != d.height, "height", std::to_string(o.height));
  reject(o.focal_px != d.focal_px, "focal_px", FormatDouble(o.focal_px));

  const LensModel lens = LensModel::FromName(LensNameOrDefault(o.lens_model, "OPENCV8"));
  Rng rng(DeriveSeed(o.seed, "rig/flir8"));
  const double amount = o.perturb ? 1.0 : 0.0;
  std::vector<Camera> cameras;
  for (int i = 0; i < 8; ++i) {
    const FlirCamera& c = kFlir8[i];
    // Draw every perturbation whether used or not, so that each camera's
    // numbers do not depend on the lens model chosen.
    const double d_az = rng.Uniform(-3, 3) * amount;
    const double d_dist = rng.Uniform(-0.05, 0.05) * amount;
    const double d_h = rng.Uniform(-0.05, 0.05) * amount;
    const Eigen::Vector3d d_aim(rng.Uniform(-0.02, 0.02) * amount,
                                rng.Uniform(-0.02, 0.02) * amount,
                                rng.Uniform(-0.02, 0.02) * amount);
    const double roll = DegToRad(rng.Uniform(-1.5, 1.5)) * amount;
    const double d_cx = rng.Uniform(-12, 12) * amount, d_cy = rng.Uniform(-12, 12) * amount;
    const double focal_scale = 1 + rng.Uniform(-0.01, 0.01) * amount;
    double distortion[8];
    const double* base = c.focal_mm == 6.0 ? kLens6mm : kLensVar;
    for (int k = 0; k < 8; ++k) distortion[k] = base[k] * (1 + rng.Uniform(-0.1, 0.1) * amount);

    const double az = DegToRad(c.azimuth_deg + d_az);
    const double dist = c.distance_m + d_dist;
    // Heights are given for the default target (z = 0.75 m); the whole rig
    // moves with the target.
    const Eigen::Vector3d center(target.x() + dist * std::cos(az),
                                 target.y() + dist * std::sin(az),
                                 target.z() + (c.height_m - 0.75) + d_h);
    const double f_px = c.focal_mm / kPixelPitchMm * focal_scale;
    const double cx = (kFlirWidth - 1) / 2.0 + d_cx, cy = (kFlirHeight - 1) / 2.0 + d_cy;
    cameras.emplace_back(CameraName(i), kFlirWidth, kFlirHeight, lens,
                         MakeIntrinsics(lens, f_px, f_px, cx, cy, distortion, 8),
                         LookAt(center, target + d_aim, roll));
  }
  return {Rig(std::move(cameras)), o.fps_hz, target};
}

SyntheticRig MakeRing(const RigPresetOptions& o, const Eigen::Vector3d& target) {
  const LensModel lens = LensModel::FromName(LensNameOrDefault(o.lens_model, "PINHOLE"));
  if (std::abs(o.height_m - target.z()) > 20 * o.radius_m)
    HB_THROW("RigPresetOptions: preset ring with height_m = ", FormatDouble(o.height_m),
             " and radius_m = ", FormatDouble(o.radius_m),
             " looks (nearly) straight down or up at the target; use a larger radius_m");
  Rng rng(DeriveSeed(o.seed, "rig/ring"));
  const double amount = o.perturb ? 1.0 : 0.0;
  std::vector<Camera> cameras;
  for (int i = 0; i < o.num_cameras; ++i) {
    const double d_az = rng.Uniform(-2, 2) * amount;
    const double d_r = rng.Uniform(-0.02, 0.02) * o.radius_m * amount;
    const double d_h = rng.Uniform(-0.02, 0.02) * amount;
    const double roll = DegToRad(rng.Uniform(-1, 1)) * amount;
    const double d_cx = rng.Uniform(-0.005, 0.005) * o.width * amount;
    const double d_cy = rng.Uniform(-0.005, 0.005) * o.height * amount;
    const double az = 2 * kPi * i / o.num_cameras + DegToRad(d_az);
    const double r = o.radius_m + d_r;
    const Eigen::Vector3d center(target.x() + r * std::cos(az), target.y() + r * std::sin(az),
                                 o.height_m + d_h);
    // The 6 mm lens's mild barrel distortion for OpenCV models, so that the
    // distortion code paths see non-zero coefficients.
    const double cx = (o.width - 1) / 2.0 + d_cx, cy = (o.height - 1) / 2.0 + d_cy;
    cameras.emplace_back(CameraName(i), o.width, o.height, lens,
                         MakeIntrinsics(lens, o.focal_px, o.focal_px, cx, cy, kLens6mm, 8),
                         LookAt(center, target, roll));
  }
  return {Rig(std::move(cameras)), o.fps_hz, target};
}

}  // namespace

const OptionFields<RigPresetOptions>& RigPresetOptions::Fields() {
  using O = RigPresetOptions;
  static const auto* f =
      &(*new OptionFields<O>("RigPresetOptions"))
           .Add("preset", &O::preset, "", "rig preset", Rule::OneOf(RigPresetNames()))
           .Add("num_cameras", &O::num_cameras, "", "(ring) number of cameras", Rule::AtLeast(1))
           .Add("radius_m", &O::radius_m, "m", "(ring) horizontal distance camera-target",
                Rule::Positive())
           .Add("height_m", &O::height_m, "m", "(ring) camera height above the floor (world z)")
           .Add("target_m", &O::target_m, "m",
                "point (x, y, z) in world every camera looks at; 3 numbers")
           .Add("width", &O::width, "px", "(ring) image width", Rule::AtLeast(1))
           .Add("height", &O::height, "px", "(ring) image height", Rule::AtLeast(1))
           .Add("focal_px", &O::focal_px, "px", "(ring) focal length", Rule::Positive())
           .Add("lens_model", &O::lens_model, "",
                "mrcal lens model; empty = preset's (flir8 OPENCV8, ring PINHOLE)")
           .Add("fps_hz", &O::fps_hz, "Hz", "frame rate", Rule::Positive())
           .Add("perturb", &O::perturb, "",
                "small seeded perturbations of position, aim, roll, principal point")
           .Add("seed", &O::seed, "", "seed of the perturbations");
  return *f;
}

void RigPresetOptions::Check() const {
  Fields().Check(*this);
  if (target_m.size() != 3)
    HB_THROW("RigPresetOptions::target_m has ", target_m.size(),
             " numbers. Violated constraint: target_m is 3 numbers (x, y, z) in metres");
  for (double v : target_m)
    if (!std::isfinite(v))
      HB_THROW("RigPresetOptions::target_m = ", FormatDouble(v),
               ". Violated constraint: target_m must be finite");
}

std::vector<std::string> RigPresetNames() { return {"flir8", "ring"}; }

SyntheticRig MakeRig(const RigPresetOptions& options) {
  // An unknown preset gets the "did you mean" message rather than Check()'s.
  const std::vector<std::string> names = RigPresetNames();
  if (std::find(names.begin(), names.end(), options.preset) == names.end())
    HB_THROW(UnknownNameMessage("rig preset", options.preset, names));
  options.Check();
  const Eigen::Vector3d target(options.target_m[0], options.target_m[1], options.target_m[2]);
  if (options.preset == "flir8") return MakeFlir8(options, target);
  return MakeRing(options, target);
}

RigidTransform LookAt(const Eigen::Vector3d& center_in_world,
                      const Eigen::Vector3d& target_in_world, double roll_rad) {
  const Eigen::Vector3d forward = target_in_world - center_in_world;
  if (!(forward.norm() > 0))
    HB_THROW("LookAt: camera centre equals the target (", center_in_world.transpose(), ")");
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d up(0, 0, 1);
  const Eigen::Vector3d x_raw = z.cross(up);
  if (x_raw.norm() < 1e-9)
    HB_THROW("LookAt: the view direction from (", center_in_world.transpose(), ") to (",
             target_in_world.transpose(), ") is vertical; the image's up is undefined");
  // Camera x right, y down (world up appears up in the image), z forward.
  Eigen::Vector3d x = x_raw.normalized();
  Eigen::Vector3d y = z.cross(x);
  // Roll about the optical axis.
  const double c = std::cos(roll_rad), s = std::sin(roll_rad);
  const Eigen::Vector3d xr = c * x + s * y, yr = -s * x + c * y;
  Eigen::Matrix3d R;
  R.row(0) = xr.transpose();
  R.row(1) = yr.transpose();
  R.row(2) = z.transpose();
  // Not RigidTransform::FromRotationMatrix: mrcal_r_from_R returns r = 0 for
  // rotations of exactly 180 degrees (a ring camera at 90 degrees azimuth
  // has one); Eigen's quaternion route is stable there.
  const Eigen::AngleAxisd axis_angle(R);
  return RigidTransform(axis_angle.angle() * axis_angle.axis(), -R * center_in_world);
}

ViewCheck::ViewCheck(const Camera& camera) : camera_(&camera), max_tan2_(0) {
  // Rays through the border (corners and edge midpoints); 10% margin in
  // tangent covers the bulge of barrel distortion between them.
  const double w = camera.width() - 0.5, h = camera.height() - 0.5;
  const double us[3] = {-0.5, w / 2, w}, vs[3] = {-0.5, h / 2, h};
  for (double u : us)
    for (double v : vs) {
      if (u == w / 2 && v == h / 2) continue;
      const Eigen::Vector3d ray = camera.Unproject(Eigen::Vector2d(u, v));
      if (!(ray.z() > 0)) {
        max_tan2_ = std::numeric_limits<double>::infinity();
        continue;
      }
      max_tan2_ = std::max(max_tan2_, (ray.x() * ray.x() + ray.y() * ray.y()) / (ray.z() * ray.z()));
    }
  max_tan2_ *= 1.1 * 1.1;
}

std::optional<Eigen::Vector2d> ViewCheck::Project(const Eigen::Vector3d& p_in_world) const {
  if (!p_in_world.allFinite()) return std::nullopt;
  const Eigen::Vector3d p = camera_->cam_from_world() * p_in_world;
  if (!(p.z() > 0) || (p.x() * p.x() + p.y() * p.y()) > max_tan2_ * p.z() * p.z())
    return std::nullopt;
  const Eigen::Vector2d q = camera_->ProjectFromCamera(p);
  if (!camera_->InImage(q)) return std::nullopt;
  return q;
}

std::vector<int> CamerasNotSeeing(const Rig& rig,
                                  const std::vector<Eigen::Vector3d>& points_in_world) {
  std::vector<int> blind;
  for (size_t c = 0; c < rig.size(); ++c) {
    const ViewCheck view(rig[c]);
    bool sees = false;
    for (const Eigen::Vector3d& p : points_in_world) {
      if (view.Project(p)) {
        sees = true;
        break;
      }
    }
    if (!sees) blind.push_back(static_cast<int>(c));
  }
  return blind;
}

std::vector<int> CamerasNotSeeing(const Rig& rig, const Points3D& points,
                                  const std::vector<int>& point_indices) {
  std::vector<int> indices = point_indices;
  if (indices.empty())
    for (int j = 0; j < points.num_points(); ++j) indices.push_back(j);
  std::vector<Eigen::Vector3d> all;
  all.reserve(static_cast<size_t>(points.num_frames()) * indices.size());
  for (int t = 0; t < points.num_frames(); ++t)
    for (int j : indices) {
      HB_CHECK(j >= 0 && j < points.num_points(), "point index ", j, " out of range");
      all.push_back(points.at(t, j));
    }
  return CamerasNotSeeing(rig, all);
}

}  // namespace hb
