#include "synthetic/subjects.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "core/angles.h"
#include "core/error.h"
#include "core/random.h"

namespace hb {
namespace {


void CheckNames(const std::vector<std::string>& names, const char* what) {
  std::set<std::string> seen;
  for (const std::string& n : names) {
    if (n.empty()) HB_THROW("SampleSubject: empty ", what, " name");
    if (!seen.insert(n).second) HB_THROW("SampleSubject: ", what, " '", n, "' listed twice");
  }
}

}  // namespace

void SubjectOptions::Check() const {
  Fields().Check(*this);
  if (marker_offset_max_m < marker_offset_sd_m)
    HB_THROW("SubjectOptions::marker_offset_max_m = ", FormatDouble(marker_offset_max_m),
             ". Violated constraint: marker_offset_max_m >= marker_offset_sd_m (",
             FormatDouble(marker_offset_sd_m), ")");
}

const OptionFields<SubjectOptions>& SubjectOptions::Fields() {
  using O = SubjectOptions;
  static const auto* f =
      &(*new OptionFields<O>("SubjectOptions"))
           .Add("sex", &O::sex, "", "sex of the sampled subjects (any = 50:50)",
                Rule::OneOf({"any", "female", "male"}))
           .Add("reference_stature_m", &O::reference_stature_m, "m",
                "stature at which every segment scale is 1 (the model's)", Rule::Positive())
           .Add("segment_scale_sd", &O::segment_scale_sd, "",
                "sd of log(scale) of each group around the stature ratio", Rule::Range(0, 0.3))
           .Add("marker_offset_sd_m", &O::marker_offset_sd_m, "m",
                "sd of each marker offset component", Rule::Range(0, 0.05))
           .Add("marker_offset_max_m", &O::marker_offset_max_m, "m", "largest marker offset",
                Rule::Range(0, 0.1))
           .Add("seat_height_m", &O::seat_height_m, "m", "seat height above the floor",
                Rule::Range(0, 2))
           .Add("thorax_position_sd_m", &O::thorax_position_sd_m, "m",
                "sd of the thorax position per axis", Rule::Range(0, 0.5))
           .Add("thorax_rotation_sd_deg", &O::thorax_rotation_sd_deg, "deg",
                "sd of thorax yaw, pitch and roll", Rule::Range(0, 30))
           .Add("seed", &O::seed, "", "seed of the subject population");
  return *f;
}

StatureDistribution StatureOf(const std::string& sex) {
  // Adult means after NHANES 2007-2010 (Fryar, Gu & Ogden 2012, Vital Health
  // Stat 11(252): about 69.3 in men, 63.8 in women); within-sex sds after the
  // National Health Survey 1960-62 (Vital Health Stat 11(8), 1965: 2.85 in and
  // 2.58 in). See docs/synthetic.md "Subjects".
  if (sex == "male") return {1.76, 0.072};
  if (sex == "female") return {1.62, 0.066};
  HB_THROW(UnknownNameMessage("sex", sex, {"female", "male"}));
}

Subject SampleSubject(const SubjectOptions& options, int index,
                      const std::vector<std::string>& scale_group_names,
                      const std::vector<std::string>& marker_names) {
  options.Check();
  if (index < 0) HB_THROW("SampleSubject: index = ", index, " must be >= 0");
  CheckNames(scale_group_names, "scale group");
  CheckNames(marker_names, "marker");

  Subject s;
  s.index = index;
  s.id = StrCat("subject_", index);
  s.scale_group_names = scale_group_names;
  s.marker_names = marker_names;
  const uint64_t seed =
      DeriveSeed(DeriveSeed(options.seed, "subject"), static_cast<uint64_t>(index));

  // Sex, then stature from its (3-sd truncated) normal by rejection.
  {
    Rng rng(DeriveSeed(seed, "sex"));
    s.sex = options.sex != "any" ? options.sex : (rng.Bernoulli(0.5) ? "female" : "male");
  }
  {
    const StatureDistribution d = StatureOf(s.sex);
    Rng rng(DeriveSeed(seed, "stature"));
    double z = rng.Normal();
    while (std::abs(z) > 3) z = rng.Normal();
    s.stature_m = d.mean_m + d.sd_m * z;
  }

  // Segment scales: stature ratio times an independent spread per group.
  const double ratio = s.stature_m / options.reference_stature_m;
  for (const std::string& g : scale_group_names) {
    Rng rng(DeriveSeed(seed, "scale:" + g));
    const double z = std::clamp(rng.Normal(), -3.0, 3.0);
    s.scales.push_back(ratio * PortableExp(options.segment_scale_sd * z));
  }

  // Marker offsets, shortened to the maximum length.
  for (const std::string& m : marker_names) {
    Rng rng(DeriveSeed(seed, "offset:" + m));
    double v[3];
    double norm2 = 0;
    for (double& c : v) {
      c = rng.Normal(0, options.marker_offset_sd_m);
      norm2 += c * c;
    }
    const double norm = std::sqrt(norm2);
    const double shrink = norm > options.marker_offset_max_m ? options.marker_offset_max_m / norm : 1;
    for (double c : v) s.marker_offsets_m.push_back(c * shrink);
  }

  // Seated thorax: jugular notch about 0.36 stature above the seat (sitting
  // height to the suprasternale; docs/synthetic.md), facing +x.
  {
    Rng rng(DeriveSeed(seed, "thorax"));
    const double sd = options.thorax_position_sd_m;
    s.thorax.position_m = Eigen::Vector3d(rng.Normal(0, sd), rng.Normal(0, sd),
                                          options.seat_height_m + 0.36 * s.stature_m +
                                              rng.Normal(0, sd));
    const double r = DegToRad(options.thorax_rotation_sd_deg);
    const double yaw = rng.Normal(0, r), pitch = rng.Normal(0, r), roll = rng.Normal(0, r);
    s.thorax.world_from_thorax = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  }
  return s;
}

}  // namespace hb
