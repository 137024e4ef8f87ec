#pragma once

// Synthetic subjects (docs/architecture.md s.7): sampled anthropometry, per-subject
// marker offsets and a seated thorax pose. docs/synthetic.md "Subjects" has
// the sources and the reasoning behind every default.
//
// Stature: a normal distribution per sex (truncated at 3 sd), NHANES-like
// adult means 1.76 m (men) and 1.62 m (women) and within-sex sds 0.072 m and
// 0.066 m; sex "any" draws either with probability 1/2 (mixture mean about
// 1.69 m, sd about 0.097 m).
// Segment scales: for every scale group g (the marker map's names, e.g.
// humerus, ulna, radius, hand, fingers)
//     scale_g = stature / reference_stature_m * exp(segment_scale_sd * z_g),
// z_g standard normal and independent per group: the stature ratio times a
// small independent spread of the segment's proportion.
// Marker offsets: per marker a 3D vector (in the marker's body frame, as the
// kinematics adds it after scaling), each component normal with sd
// marker_offset_sd_m, the vector shortened to at most marker_offset_max_m.
// Thorax: seated, facing world +x; the jugular notch at height
// seat_height_m + 0.36 stature, plus small seeded shifts and rotations.
//
// Determinism: subject k of a seed is always the same, whatever other
// subjects were sampled before, and each quantity has its own sub-stream
// (adding a scale group or a marker does not change the others).

#include <cstdint>
#include <string>
#include <vector>

#include "core/options.h"
#include "synthetic/motions.h"

namespace hb {

struct SubjectOptions {
  std::string sex = "any";               // any (50:50), female or male
  double reference_stature_m = 1.75;     // stature at which all scales are 1 (the model's, models/arm_hand_right.xml)
  double segment_scale_sd = 0.04;        // sd of the log of each group's scale around the stature ratio
  double marker_offset_sd_m = 0.003;     // sd of each offset component, metres
  double marker_offset_max_m = 0.008;    // largest offset length, metres
  double seat_height_m = 0.45;           // seat height above the floor (world z = 0), metres
  double thorax_position_sd_m = 0.015;   // sd of the thorax position per axis, metres
  double thorax_rotation_sd_deg = 3;     // sd of the thorax yaw, pitch and roll, degrees
  uint64_t seed = 0;                     // seed of the subject population

  // Throws "SubjectOptions::field = value. Violated constraint: rule".
  void Check() const;
  static const OptionFields<SubjectOptions>& Fields();
};

// One sampled subject.
struct Subject {
  std::string id;                              // "subject_<index>"
  int index = 0;
  std::string sex;                             // female or male
  double stature_m = 0;
  std::vector<std::string> scale_group_names;  // S, as passed in
  std::vector<double> scales;                  // [S], dimensionless
  std::vector<std::string> marker_names;       // J, as passed in
  std::vector<double> marker_offsets_m;        // [J][3], metres, in the marker's body frame
  ThoraxPose thorax;                           // seated thorax pose in world
};

// Samples subject `index` (>= 0) of the population `options.seed`. Throws
// hb::Error for options that fail Check(), a negative index, or an empty or
// repeated group or marker name (naming it).
Subject SampleSubject(const SubjectOptions& options, int index,
                      const std::vector<std::string>& scale_group_names,
                      const std::vector<std::string>& marker_names);

// Mean and sd of the stature of one sex ("female" or "male"), metres.
struct StatureDistribution {
  double mean_m;
  double sd_m;
};
StatureDistribution StatureOf(const std::string& sex);

}  // namespace hb
