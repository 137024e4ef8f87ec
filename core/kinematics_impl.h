#pragma once

// Templated forward kinematics of KinematicModel (included by core/kinematics.h).
// Mirrors mj_kinematics (MuJoCo 2.2, engine_core_smooth.c) body by body, with
// the scales applied to body_pos, site_pos and jnt_pos and rotation vectors in
// place of MuJoCo's quaternions for free and ball joints.

#include <ceres/jet.h>
#include <limits>

// The small fixed-size helpers below are forced inline: called out of line,
// their 3x3 results travel through memory, which costs more than the products.
#if defined(__GNUC__)
#define HB_KINEMATICS_INLINE inline __attribute__((always_inline))
#else
#define HB_KINEMATICS_INLINE inline
#endif

namespace hb {

namespace kinematics_internal {

// Rotation by angle about a unit axis (Rodrigues' formula).
template <typename T>
Eigen::Matrix<T, 3, 3> AxisAngle(const Eigen::Vector3d& axis, const T& angle) {
  using std::cos;
  using std::sin;
  const T c = cos(angle);
  const T s = sin(angle);
  const T v = T(1.0) - c;
  const double x = axis.x(), y = axis.y(), z = axis.z();
  Eigen::Matrix<T, 3, 3> r;
  r(0, 0) = c + v * (x * x);
  r(0, 1) = v * (x * y) - s * z;
  r(0, 2) = v * (x * z) + s * y;
  r(1, 0) = v * (x * y) + s * z;
  r(1, 1) = c + v * (y * y);
  r(1, 2) = v * (y * z) - s * x;
  r(2, 0) = v * (x * z) - s * y;
  r(2, 1) = v * (y * z) + s * x;
  r(2, 2) = c + v * (z * z);
  return r;
}

// Rotation matrix of a rotation vector (angle * unit axis). Written here rather
// than ceres::AngleAxisToRotationMatrix because Jet division computes its value
// as a * (1 / b), which differs from a / b in the last bit: with one reciprocal
// the double and Jet paths stay bit-identical. First order below sqrt(eps).
template <typename T>
Eigen::Matrix<T, 3, 3> RotationVector(const T* r) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
  Eigen::Matrix<T, 3, 3> m;
  if (theta2 > T(std::numeric_limits<double>::epsilon())) {
    const T theta = sqrt(theta2);
    const T inv = T(1.0) / theta;
    const T x = r[0] * inv, y = r[1] * inv, z = r[2] * inv;
    const T c = cos(theta);
    const T s = sin(theta);
    const T v = T(1.0) - c;
    m(0, 0) = c + v * (x * x);
    m(0, 1) = v * (x * y) - s * z;
    m(0, 2) = v * (x * z) + s * y;
    m(1, 0) = v * (x * y) + s * z;
    m(1, 1) = c + v * (y * y);
    m(1, 2) = v * (y * z) - s * x;
    m(2, 0) = v * (x * z) - s * y;
    m(2, 1) = v * (y * z) + s * x;
    m(2, 2) = c + v * (z * z);
  } else {
    m(0, 0) = T(1.0);
    m(0, 1) = -r[2];
    m(0, 2) = r[1];
    m(1, 0) = r[2];
    m(1, 1) = T(1.0);
    m(1, 2) = -r[0];
    m(2, 0) = -r[1];
    m(2, 1) = r[0];
    m(2, 2) = T(1.0);
  }
  return m;
}

template <typename T>
Eigen::Matrix<T, 3, 1> Cast(const Eigen::Vector3d& v) {
  return Eigen::Matrix<T, 3, 1>(T(v.x()), T(v.y()), T(v.z()));
}

// Products written out in a fixed order so that the double and Jet
// instantiations perform the same floating-point operations (Eigen's
// vectorised double kernels may associate sums differently).
template <typename T, typename U>
HB_KINEMATICS_INLINE Eigen::Matrix<T, 3, 3> Mul(const Eigen::Matrix<T, 3, 3>& a, const Eigen::Matrix<U, 3, 3>& b) {
  Eigen::Matrix<T, 3, 3> c;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c(i, j) = a(i, 0) * b(0, j) + a(i, 1) * b(1, j) + a(i, 2) * b(2, j);
  return c;
}

template <typename T, typename U>
HB_KINEMATICS_INLINE Eigen::Matrix<T, 3, 1> Mul(const Eigen::Matrix<T, 3, 3>& a, const Eigen::Matrix<U, 3, 1>& v) {
  Eigen::Matrix<T, 3, 1> c;
  for (int i = 0; i < 3; ++i) c(i) = a(i, 0) * v(0) + a(i, 1) * v(1) + a(i, 2) * v(2);
  return c;
}

// a * v for a constant v whose zero components are flagged clear in `mask`
// (bit k set: v(k) != 0): the terms of the zero components are skipped, the
// others summed in the same order as Mul, so the value equals Mul's (an
// exactly zero term does not change a sum) at a fraction of the work.
template <typename T, typename U>
HB_KINEMATICS_INLINE Eigen::Matrix<T, 3, 1> MulMasked(const Eigen::Matrix<T, 3, 3>& a,
                                                      const Eigen::Matrix<U, 3, 1>& v, int mask) {
  Eigen::Matrix<T, 3, 1> c;
  switch (mask) {
    case 0:
      c.setConstant(T(0.0));
      break;
    case 1:
      for (int i = 0; i < 3; ++i) c(i) = a(i, 0) * v(0);
      break;
    case 2:
      for (int i = 0; i < 3; ++i) c(i) = a(i, 1) * v(1);
      break;
    case 4:
      for (int i = 0; i < 3; ++i) c(i) = a(i, 2) * v(2);
      break;
    case 3:
      for (int i = 0; i < 3; ++i) c(i) = a(i, 0) * v(0) + a(i, 1) * v(1);
      break;
    case 5:
      for (int i = 0; i < 3; ++i) c(i) = a(i, 0) * v(0) + a(i, 2) * v(2);
      break;
    case 6:
      for (int i = 0; i < 3; ++i) c(i) = a(i, 1) * v(1) + a(i, 2) * v(2);
      break;
    default:
      c = Mul(a, v);
      break;
  }
  return c;
}

// Bit k set when v(k) != 0 (the mask of MulMasked).
inline int NonZeroMask(const Eigen::Vector3d& v) {
  return (v(0) != 0 ? 1 : 0) | (v(1) != 0 ? 2 : 0) | (v(2) != 0 ? 4 : 0);
}

// rot <- rot * AxisAngle(axis, angle) for an axis along +-e_A (the sign
// folded into e = sin(angle) * sign; d = cos + (1 - cos), AxisAngle's diagonal
// entry on the axis). The two non-trivial columns are two-term sums of the
// same products as in Mul(rot, AxisAngle(...)) (the other terms are exact
// zeros), so the value is the same, with 15 products instead of 27 and no
// AxisAngle matrix.
template <int A, typename T>
HB_KINEMATICS_INLINE void RotateAboutUnitAxisInPlace(Eigen::Matrix<T, 3, 3>* rot, const T& c,
                                                     const T& e, const T& d) {
  constexpr int b = A == 2 ? 0 : A + 1;
  constexpr int cc = A == 0 ? 2 : A - 1;
  const T ne = -e;
  Eigen::Matrix<T, 3, 3>& r = *rot;
  for (int i = 0; i < 3; ++i) {
    const T rb = r(i, b);
    const T rc = r(i, cc);
    r(i, A) = r(i, A) * d;
    r(i, b) = rb * c + rc * e;
    r(i, cc) = rb * ne + rc * c;
  }
}

template <typename T>
HB_KINEMATICS_INLINE void RotateAboutUnitAxis(Eigen::Matrix<T, 3, 3>* rot, int a, const T& c,
                                              const T& e, const T& d) {
  switch (a) {
    case 0: RotateAboutUnitAxisInPlace<0>(rot, c, e, d); break;
    case 1: RotateAboutUnitAxisInPlace<1>(rot, c, e, d); break;
    default: RotateAboutUnitAxisInPlace<2>(rot, c, e, d); break;
  }
}

}  // namespace kinematics_internal

// The stages below are forced inline: together they are the one kernel that the
// double and Jet paths run, as fast as when it was written as a single function.
template <typename T>
void KinematicModel::Evaluate(const T* coordinates, const T* scales, const T* offsets,
                              T* markers, KinematicFrames<T>* frames) const {
  const int nb = num_bodies();
  const int nj = num_joints();
  KinematicFrames<T>& f = *frames;
  f.bodies.resize(nb);
  f.body_scale.resize(nb);
  f.joint_value.resize(nj);
  f.joint_axis.resize(nj);
  f.joint_anchor.resize(nj);
  f.joint_frame.resize(nj);
  f.body_offset.resize(nb);
  f.anchor_shift.resize(nb);
  EvaluateJointValues(coordinates, &f);
  EvaluateBodyScales(scales, &f);
  EvaluateBodyPoses(coordinates, &f);
  EvaluateMarkers(offsets, f, markers);
}

template <typename T>
HB_KINEMATICS_INLINE void KinematicModel::EvaluateJointValues(const T* coordinates,
                                                              KinematicFrames<T>* frames) const {
  // Scalar joint values: coordinates, then couplings in dependency order.
  KinematicFrames<T>& f = *frames;
  const int nj = num_joints();
  for (int j = 0; j < nj; ++j) {
    const KinematicJoint& joint = joints_[j];
    if ((joint.kind == JointKind::kHinge || joint.kind == JointKind::kSlide) && joint.coordinate >= 0)
      f.joint_value[j] = coordinates[joint.coordinate];
  }
  for (int c : coupling_order_) {
    const JointCoupling& k = couplings_[c];
    T value = T(k.polycoef[0]);
    if (k.independent >= 0) {
      const T d = f.joint_value[k.independent] - joints_[k.independent].reference;
      value += d * (T(k.polycoef[1]) + d * (T(k.polycoef[2]) + d * (T(k.polycoef[3]) + d * T(k.polycoef[4]))));
    }
    f.joint_value[k.dependent] = value + joints_[k.dependent].reference;
  }
}

template <typename T>
HB_KINEMATICS_INLINE void KinematicModel::EvaluateBodyScales(const T* scales,
                                                             KinematicFrames<T>* frames) const {
  // Body scales: product of the scales of the groups that list the body.
  const int nb = num_bodies();
  for (int b = 0; b < nb; ++b) {
    T s = T(1.0);
    for (int g : bodies_[b].scale_groups) s *= scales[g];
    frames->body_scale[b] = s;
  }
}

template <typename T>
HB_KINEMATICS_INLINE void KinematicModel::EvaluateBodyPoses(const T* coordinates,
                                                            KinematicFrames<T>* frames) const {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Mat3 = Eigen::Matrix<T, 3, 3>;
  namespace ki = kinematics_internal;
  KinematicFrames<T>& f = *frames;
  f.bodies[0].rotation = Mat3::Identity();
  f.bodies[0].position = Vec3::Zero();
  f.body_offset[0] = Vec3::Zero();
  f.anchor_shift[0] = Vec3::Zero();
  const int nb = num_bodies();
  for (int b = 1; b < nb; ++b) {
    const KinematicBody& body = bodies_[b];
    const BodyPose<T>& parent = f.bodies[body.parent];
    const T& s_parent = f.body_scale[body.parent];
    const T& s_own = f.body_scale[b];
    Mat3 rot;
    Vec3 pos;
    Vec3 shift = Vec3::Zero();
    const bool free = body.num_joints > 0 && joints_[body.first_joint].kind == JointKind::kFree;
    if (free) {
      // A free joint sets the world pose directly (mj_kinematics ignores body_pos/quat).
      const KinematicJoint& joint = joints_[body.first_joint];
      const T* q = coordinates + joint.coordinate;
      pos = Vec3(q[0], q[1], q[2]);
      rot = ki::RotationVector(q + 3);
      f.body_offset[b] = Vec3::Zero();
      f.joint_anchor[body.first_joint] = pos;
      f.joint_frame[body.first_joint] = Mat3::Identity();
    } else {
      const Vec3 offset = ki::MulMasked(parent.rotation, body.pos, body_pos_mask_[b]);
      f.body_offset[b] = offset;
      pos = parent.position + offset * s_parent;
      rot = body.identity_rotation ? parent.rotation : ki::Mul(parent.rotation, body.rotation);
      for (int j = body.first_joint; j < body.first_joint + body.num_joints; ++j)
        EvaluateJoint(j, coordinates, s_own, &rot, &pos, &shift, &f);
    }
    f.anchor_shift[b] = shift;
    f.bodies[b].rotation = rot;
    f.bodies[b].position = pos;
  }
}

template <typename T>
HB_KINEMATICS_INLINE void KinematicModel::EvaluateJoint(int j, const T* coordinates, const T& s_own,
                                                        Eigen::Matrix<T, 3, 3>* rot_io,
                                                        Eigen::Matrix<T, 3, 1>* pos_io,
                                                        Eigen::Matrix<T, 3, 1>* shift_io,
                                                        KinematicFrames<T>* frames) const {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  namespace ki = kinematics_internal;
  KinematicFrames<T>& f = *frames;
  Eigen::Matrix<T, 3, 3>& rot = *rot_io;
  Vec3& pos = *pos_io;
  Vec3& shift = *shift_io;
  const KinematicJoint& joint = joints_[j];
  if (joint.kind == JointKind::kBall) f.joint_frame[j] = rot;  // only balls need it
  switch (joint.kind) {
    case JointKind::kHinge: {
      const T angle = f.joint_value[j] - joint.reference;
      const int a = joint_unit_axis_[j];
      if (a >= 0 && !joint.has_anchor) {
        // Axis along +-e_a: same values as the general branch below, fewer products.
        using std::cos;
        using std::sin;
        const double sign = joint.axis(a);
        for (int i = 0; i < 3; ++i) f.joint_axis[j](i) = rot(i, a) * sign;
        f.joint_anchor[j] = pos;
        const T c = cos(angle);
        const T s = sin(angle);
        const T v = T(1.0) - c;
        ki::RotateAboutUnitAxis(&rot, a, c, T(s * sign), T(c + v));
        break;
      }
      f.joint_axis[j] = ki::Mul(rot, joint.axis);
      if (joint.has_anchor) {
        const Vec3 before = ki::Mul(rot, joint.anchor);
        const Vec3 anchor = pos + before * s_own;
        rot = ki::Mul(rot, ki::AxisAngle(joint.axis, angle));
        const Vec3 after = ki::Mul(rot, joint.anchor);
        pos = anchor - after * s_own;
        shift += before - after;
        f.joint_anchor[j] = anchor;
      } else {
        f.joint_anchor[j] = pos;
        rot = ki::Mul(rot, ki::AxisAngle(joint.axis, angle));
      }
      break;
    }
    case JointKind::kSlide: {
      f.joint_axis[j] = ki::Mul(rot, joint.axis);
      f.joint_anchor[j] = pos + ki::Mul(rot, joint.anchor) * s_own;
      pos += f.joint_axis[j] * (f.joint_value[j] - joint.reference);
      break;
    }
    case JointKind::kBall: {
      const Vec3 before = ki::Mul(rot, joint.anchor);
      const Vec3 anchor = pos + before * s_own;
      rot = ki::Mul(rot, ki::RotationVector(coordinates + joint.coordinate));
      const Vec3 after = ki::Mul(rot, joint.anchor);
      pos = anchor - after * s_own;
      shift += before - after;
      f.joint_anchor[j] = anchor;
      break;
    }
    case JointKind::kFree:
      break;  // only as the first joint of a top-level body (MuJoCo enforces it)
  }
}

template <typename T>
HB_KINEMATICS_INLINE void KinematicModel::EvaluateMarkers(const T* offsets,
                                                          const KinematicFrames<T>& f,
                                                          T* markers) const {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  namespace ki = kinematics_internal;
  for (int m = 0; m < num_markers(); ++m) {
    const KinematicMarker& marker = markers_[m];
    const BodyPose<T>& body = f.bodies[marker.body];
    const int mask = marker_pos_mask_[m];
    Vec3 world;
    if (offsets != nullptr) {
      Vec3 local = ki::Cast<T>(marker.pos) * f.body_scale[marker.body];
      local += Vec3(offsets[3 * m], offsets[3 * m + 1], offsets[3 * m + 2]);
      world = body.position + ki::Mul(body.rotation, local);
    } else if (mask == 0) {
      world = body.position;  // site at the body origin: + R * 0 changes nothing
    } else {
      // (R * pos) * s equals R * (pos * s) only up to rounding: keep the order.
      Vec3 local = ki::Cast<T>(marker.pos) * f.body_scale[marker.body];
      world = body.position + ki::MulMasked(body.rotation, local, mask);
    }
    markers[3 * m] = world.x();
    markers[3 * m + 1] = world.y();
    markers[3 * m + 2] = world.z();
  }
}

}  // namespace hb
