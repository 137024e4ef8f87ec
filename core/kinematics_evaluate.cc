// The checked double path of KinematicModel: input checks, Markers, Evaluate
// (forward kinematics from core/kinematics_impl.h, then the Jacobian of
// core/kinematics_jacobian.cc) and the batched calls over frames.
#include "core/kinematics.h"

#include "core/error.h"

namespace hb {

void KinematicModel::CheckInputs(const double* coordinates, int n, const Eigen::VectorXd& scales,
                                 const MarkerPoints& offsets, const std::string& frame) const {
  // The prefix is built only when there is an error (this runs on every call).
  auto who = [&] { return "model '" + source_ + "'" + frame; };
  if (n != num_coordinates())
    HB_THROW(who(), ": expected ", num_coordinates(), " coordinates (", Join(CoordinateNames(), ", "),
             "), got ", n);
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(coordinates[i]))
      HB_THROW(who(), ": coordinate ", i, " (", coordinates_[i].name, ") is ", coordinates[i],
               "; coordinates must be finite");
  if (scales.size() != 0) {
    if (scales.size() != num_scales()) {
      std::vector<std::string> names;
      for (const ScaleGroup& g : scale_groups_) names.push_back(g.name);
      HB_THROW(who(), ": expected ", num_scales(), " scales (", Join(names, ", "), "), got ",
               scales.size());
    }
    for (int g = 0; g < num_scales(); ++g)
      if (!std::isfinite(scales[g]) || scales[g] <= 0)
        HB_THROW(who(), ": scale of group '", scale_groups_[g].name, "' is ", scales[g],
                 "; scales must be finite and > 0");
  }
  if (offsets.size() != 0) {
    if (offsets.rows() != num_markers())
      HB_THROW(who(), ": expected ", num_markers(), " marker offsets (one 3D row per marker), got ",
               offsets.rows());
    for (int mk = 0; mk < num_markers(); ++mk)
      if (!offsets.row(mk).allFinite())
        HB_THROW(who(), ": offset of marker '", markers_[mk].keypoint, "' is not finite");
  }
}

MarkerPoints KinematicModel::Markers(const Eigen::VectorXd& coordinates,
                                     const Eigen::VectorXd& scales,
                                     const MarkerPoints& offsets) const {
  KinematicsResult result;
  Evaluate(coordinates, scales, offsets, false, &result);
  return result.markers;
}

void KinematicModel::Evaluate(const Eigen::VectorXd& coordinates, const Eigen::VectorXd& scales,
                              const MarkerPoints& offsets, bool with_jacobian,
                              KinematicsResult* result) const {
  Evaluate(coordinates, scales, offsets, with_jacobian ? JacobianForm::kDense : JacobianForm::kNone,
           result);
}

namespace {

// Offsets that are all zero are passed to the kernel as nullptr (x + 0 = x:
// the same values, without the offset terms).
const double* OffsetsOrNull(const MarkerPoints& offsets) {
  if (offsets.size() == 0) return nullptr;
  const double* o = offsets.data();
  for (Eigen::Index i = 0; i < offsets.size(); ++i)
    if (o[i] != 0.0) return o;
  return nullptr;
}

}  // namespace

void KinematicModel::Evaluate(const Eigen::VectorXd& coordinates, const Eigen::VectorXd& scales,
                              const MarkerPoints& offsets, JacobianForm form,
                              KinematicsResult* result) const {
  CheckInputs(coordinates.data(), static_cast<int>(coordinates.size()), scales, offsets, "");
  const Eigen::VectorXd unit = scales.size() == 0 ? UnitScales() : Eigen::VectorXd();
  const double* s = scales.size() == 0 ? unit.data() : scales.data();
  result->markers.resize(num_markers(), 3);
  Evaluate(coordinates.data(), s, OffsetsOrNull(offsets), result->markers.data(), &result->frames);
  if (form != JacobianForm::kNone) Jacobian(coordinates.data(), s, form, result);
}

void KinematicModel::CheckBatchInputs(
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& coordinates,
    const Eigen::VectorXd& scales, const MarkerPoints& offsets, Eigen::VectorXd* unit,
    const double** kernel_scales, const double** kernel_offsets) const {
  const int frames = static_cast<int>(coordinates.rows());
  const int cols = static_cast<int>(coordinates.cols());
  for (int t = 0; t < frames; ++t)
    CheckInputs(coordinates.row(t).data(), cols, t == 0 ? scales : Eigen::VectorXd(),
                t == 0 ? offsets : MarkerPoints(), " frame " + std::to_string(t));
  if (scales.size() == 0) *unit = UnitScales();
  *kernel_scales = scales.size() == 0 ? unit->data() : scales.data();
  *kernel_offsets = OffsetsOrNull(offsets);
}

MarkerPoints KinematicModel::MarkersBatch(
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& coordinates,
    const Eigen::VectorXd& scales, const MarkerPoints& offsets) const {
  const int frames = static_cast<int>(coordinates.rows());
  Eigen::VectorXd unit;
  const double* s;
  const double* o;
  CheckBatchInputs(coordinates, scales, offsets, &unit, &s, &o);
  MarkerPoints out(static_cast<Eigen::Index>(frames) * num_markers(), 3);
  KinematicFrames<double> work;
  for (int t = 0; t < frames; ++t)
    Evaluate(coordinates.row(t).data(), s, o, out.data() + 3 * static_cast<size_t>(t) * num_markers(),
             &work);
  return out;
}

void KinematicModel::EvaluateBatch(
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& coordinates,
    const Eigen::VectorXd& scales, const MarkerPoints& offsets, bool with_jacobian,
    std::vector<KinematicsResult>* results) const {
  const int frames = static_cast<int>(coordinates.rows());
  Eigen::VectorXd unit;
  const double* s;
  const double* o;
  CheckBatchInputs(coordinates, scales, offsets, &unit, &s, &o);
  results->resize(frames);
  for (int t = 0; t < frames; ++t) {
    KinematicsResult& r = (*results)[t];
    r.markers.resize(num_markers(), 3);
    Evaluate(coordinates.row(t).data(), s, o, r.markers.data(), &r.frames);
    if (with_jacobian) Jacobian(coordinates.row(t).data(), s, JacobianForm::kDense, &r);
  }
}

}  // namespace hb
