#include "synthetic/trial.h"

#include <mujoco/mujoco.h>

#include <optional>

#include "core/error.h"
#include "core/random.h"

namespace hb {

namespace {

// The warnings for cameras that never see the hand.
void WarnCamerasNotSeeing(const Rig& rig, SyntheticTrial* out) {
  const GroundTruth& gt = *out->trial.ground_truth;
  for (int c : CamerasNotSeeing(rig, gt.keypoints_in_world, out->trial.keypoints.hand_indices()))
    out->warnings.push_back(StrCat("camera '", rig[c].name(), "' never sees the hand in trial '",
                                   out->trial.id, "'"));
}

// The trial's kinematics with another model as the generator
// (synthetic/generator.h): the motion, subject and keypoint set are the fit
// model's, the bodies that move are the generator's.
SyntheticTrial GenerateWithOtherModel(const KinematicModel& model, const MarkerMap& map,
                                      const Rig& rig, const SyntheticTrialOptions& options,
                                      const Motion& motion, SyntheticTrial out) {
  (void)map;
  const int T = motion.num_frames();
  const int J = model.num_markers();
  const Generator* generator = options.generator;
  std::optional<Generator> varied;
  if (options.anatomy.enabled) {
    const KinematicModel& a = generator->model();
    out.anatomy = SampleAnatomy(a.mj_model(), options.anatomy, options.seed, options.subject_index,
                                HandJointNames(a, out.trial.keypoints.hand_indices()));
    mjModel* m = ApplyAnatomy(a.mj_model(), out.anatomy);
    std::shared_ptr<const KinematicModel> km;
    try {
      km = std::make_shared<const KinematicModel>(
          KinematicModel::FromMjModel(m, generator->map().markers, a.source()));
    } catch (...) {
      mj_deleteModel(m);
      throw;
    }
    mj_deleteModel(m);
    varied.emplace(generator->WithModel(km));
    generator = &*varied;
  }
  MarkerPoints offsets(J, 3);
  for (int j = 0; j < J; ++j)
    for (int k = 0; k < 3; ++k) offsets(j, k) = out.subject.marker_offsets_m[3 * j + k];
  Generator::Frames frames = generator->Generate(motion.values, T, out.subject.scales, offsets);
  for (std::string& w : frames.warnings) out.warnings.push_back(StrCat("trial '", out.trial.id, "': ", w));

  GroundTruth gt;
  gt.keypoints_in_world = Points3D(T, J);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < J; ++j)
      gt.keypoints_in_world.at(t, j) = frames.markers.row(t * J + j).transpose();
  gt.joint_names = model.CoordinateNames();
  for (const Coordinate& c : model.coordinates()) gt.joint_kinds.push_back(c.kind);
  gt.joint_angles = std::move(frames.coordinates);
  for (const ScaleGroup& g : model.scale_groups()) gt.scale_group_names.push_back(g.name);
  gt.scales = out.subject.scales;
  gt.marker_offsets_m = out.subject.marker_offsets_m;

  if (options.occlusion) {
    const KinematicModel& a = generator->model();
    OcclusionOptions oo = options.occlusion_options;
    oo.geom_groups = generator->map().occlusion_geom_groups;
    OcclusionChecker checker(a.mj_model(), OcclusionPoints(a.mj_model(), generator->map().markers.markers()),
                             generator->map().markers.scale_groups(),
                             generator->GeneratorScales(out.subject.scales),
                             out.subject.marker_offsets_m, oo);
    const std::vector<double> qpos =
        QposFromCoordinates(a.mj_model(), a.CoordinateNames(), frames.generator_values, T);
    const int nq = a.mj_model()->nq;
    const size_t C = rig.size();
    gt.occluded.assign(static_cast<size_t>(T) * C * J, 0);
    std::vector<Eigen::Vector3d> centres(C);
    for (int t = 0; t < T; ++t) {
      // The cameras in the generator's world frame of this frame.
      const Eigen::Isometry3d from_world = frames.world_from_generator_world[t].inverse();
      for (size_t c = 0; c < C; ++c) centres[c] = from_world * rig[c].CenterInWorld();
      checker.ComputeFrame(&qpos[static_cast<size_t>(t) * nq], centres,
                           &gt.occluded[static_cast<size_t>(t) * C * J]);
    }
  }
  out.trial.ground_truth = std::move(gt);
  WarnCamerasNotSeeing(rig, &out);
  return out;
}

// Stages of GenerateSyntheticTrial.

// Keypoint set: the map's built-in set, or the model's marker names.
KeypointSet TrialKeypointSet(const KinematicModel& model, const MarkerMap& map) {
  const std::vector<std::string> names = model.KeypointNames();
  if (map.keypoint_set().empty()) return KeypointSet(model.name() + "_markers", names, {});
  KeypointSet keypoints = KeypointSet::Builtin(map.keypoint_set());
  if (keypoints.names() != names)
    HB_THROW("model '", model.source(), "': its markers are not the keypoint set '",
             map.keypoint_set(), "' in order");
  return keypoints;
}

// The model with the subject's anatomy (sampled into out->anatomy), or
// nothing when anatomy is off.
std::optional<KinematicModel> WithAnatomy(const KinematicModel& model, const MarkerMap& map,
                                          const SyntheticTrialOptions& options,
                                          SyntheticTrial* out) {
  std::optional<KinematicModel> varied;
  if (options.anatomy.enabled) {
    out->anatomy = SampleAnatomy(model.mj_model(), options.anatomy, options.seed,
                                 options.subject_index,
                                 HandJointNames(model, out->trial.keypoints.hand_indices()));
    mjModel* m = ApplyAnatomy(model.mj_model(), out->anatomy);
    try {
      varied.emplace(KinematicModel::FromMjModel(m, map, model.source()));
    } catch (...) {
      mj_deleteModel(m);
      throw;
    }
    mj_deleteModel(m);
  }
  return varied;
}

// Forward kinematics of the scaled generator (the model or its anatomy
// variant) with the subject's offsets, and the ground truth of the model's
// coordinates (without the scale group names and occlusion).
GroundTruth GeneratorGroundTruth(const KinematicModel& model, const KinematicModel& generator,
                                 const Motion& motion, const Subject& subject) {
  const int T = motion.num_frames();
  const int Q = motion.num_coordinates();
  const int J = model.num_markers();
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> q(T, Q);
  for (int t = 0; t < T; ++t)
    for (int k = 0; k < Q; ++k) q(t, k) = motion.at(t, k);
  const Eigen::VectorXd scales =
      Eigen::Map<const Eigen::VectorXd>(subject.scales.data(), subject.scales.size());
  MarkerPoints offsets(J, 3);
  for (int j = 0; j < J; ++j)
    for (int k = 0; k < 3; ++k) offsets(j, k) = subject.marker_offsets_m[3 * j + k];
  const MarkerPoints markers = generator.MarkersBatch(q, scales, offsets);

  GroundTruth gt;
  gt.keypoints_in_world = Points3D(T, J);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < J; ++j) gt.keypoints_in_world.at(t, j) = markers.row(t * J + j).transpose();
  gt.joint_names = model.CoordinateNames();
  for (const Coordinate& c : model.coordinates()) gt.joint_kinds.push_back(c.kind);
  gt.joint_angles = motion.values;
  gt.scales = subject.scales;
  gt.marker_offsets_m = subject.marker_offsets_m;
  return gt;
}

}  // namespace

SyntheticTrial GenerateSyntheticTrial(const KinematicModel& model, const MarkerMap& map,
                                      const Rig& rig, const SyntheticTrialOptions& options) {
  if (rig.empty()) HB_THROW("synthetic trial '", options.trial_id, "': the rig has no cameras");
  SyntheticTrial out;
  Trial& trial = out.trial;
  trial.id = options.trial_id;
  trial.subject = options.subject_id;
  trial.task = options.motion.task;
  trial.rig = rig;
  const std::vector<std::string> names = model.KeypointNames();
  trial.keypoints = TrialKeypointSet(model, map);

  // Subject: one population per experiment seed, subject k fixed within it.
  SubjectOptions so = options.subject;
  so.seed = DeriveSeed(options.seed, "subjects");
  std::vector<std::string> groups;
  for (const ScaleGroup& g : model.scale_groups()) groups.push_back(g.name);
  out.subject = SampleSubject(so, options.subject_index, groups, names);

  // Motion: its own stream per (subject, task, repetition).
  MotionOptions mo = options.motion;
  mo.seed = DeriveSeed(DeriveSeed(DeriveSeed(options.seed, "motion"), options.subject_id),
                       StrCat(mo.task, "_", options.trial_index));
  const std::vector<std::string> coords = model.CoordinateNames();
  const Motion motion =
      GenerateMotion(mo, coords, JointLimits::FromModel(model.mj_model()), out.subject.thorax);
  out.static_frame = motion.static_frame;
  out.warnings = motion.warnings;
  const int T = motion.num_frames();

  // The generator: the model, or a copy with this subject's anatomy. Subject
  // k has the same anatomy in all its trials.
  options.anatomy.Check();
  if (options.generator) return GenerateWithOtherModel(model, map, rig, options, motion, std::move(out));
  const std::optional<KinematicModel> varied = WithAnatomy(model, map, options, &out);
  const KinematicModel& generator = varied ? *varied : model;

  GroundTruth gt = GeneratorGroundTruth(model, generator, motion, out.subject);
  gt.scale_group_names = groups;

  // Self-occlusion: rays from every camera centre to every marker.
  if (options.occlusion) {
    OcclusionChecker checker(generator.mj_model(), OcclusionPoints(generator.mj_model(), map.markers()),
                             map.scale_groups(),
                             out.subject.scales, out.subject.marker_offsets_m,
                             options.occlusion_options);
    std::vector<Eigen::Vector3d> centres;
    for (const Camera& c : rig.cameras()) centres.push_back(c.CenterInWorld());
    const std::vector<double> qpos = QposFromCoordinates(generator.mj_model(), coords, motion.values, T);
    gt.occluded = checker.Compute(qpos, T, centres);
  }

  // A camera that never sees the hand is worth a warning, not an error.
  trial.ground_truth = std::move(gt);
  WarnCamerasNotSeeing(rig, &out);
  return out;
}

}  // namespace hb
