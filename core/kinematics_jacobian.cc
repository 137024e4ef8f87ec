// The analytic Jacobian of the double path (KinematicModel::Jacobian): d markers /
// d coordinates in the dense or compact form, d markers / d scales and d marker /
// d offset, from the frames the forward kinematics (core/kinematics_impl.h) left
// and the static term lists built in core/kinematics_build.cc.
#include "core/kinematics.h"

#include <Eigen/Geometry>

namespace hb {

namespace {

// The columns of one hinge joint: d x / d angle = (dvalue * axis) x (x - anchor)
// for each of its n markers (x at xs + element[i], written at jq + dest[i]).
// The first term of a column for a marker writes it, later ones (couplings
// onto the same coordinate) add; `i < num_first` is the same for a whole run
// of terms, so the branch predicts well.
HB_KINEMATICS_INLINE void HingeColumns(const Eigen::Vector3d& axis, const Eigen::Vector3d& anchor,
                                       double dvalue, const double* xs, const int* element,
                                       const int* dest, int n, int num_first, double* jq) {
  const double a0 = dvalue * axis.x(), a1 = dvalue * axis.y(), a2 = dvalue * axis.z();
  const double p0 = anchor.x(), p1 = anchor.y(), p2 = anchor.z();
  for (int i = 0; i < n; ++i) {
    const double* x = xs + element[i];
    const double d0 = x[0] - p0, d1 = x[1] - p1, d2 = x[2] - p2;
    const double v0 = a1 * d2 - a2 * d1;
    const double v1 = a2 * d0 - a0 * d2;
    const double v2 = a0 * d1 - a1 * d0;
    double* out = jq + dest[i];
    if (i < num_first) {
      out[0] = v0;
      out[1] = v1;
      out[2] = v2;
    } else {
      out[0] += v0;
      out[1] += v1;
      out[2] += v2;
    }
  }
}

// The columns of one slide joint: d x / d value = dvalue * axis (as HingeColumns).
HB_KINEMATICS_INLINE void SlideColumns(const Eigen::Vector3d& axis, double dvalue,
                                       const int* dest, int n, int num_first, double* jq) {
  const Eigen::Vector3d a = dvalue * axis;
  for (int i = 0; i < n; ++i) {
    double* out = jq + dest[i];
    if (i < num_first) {
      out[0] = a.x();
      out[1] = a.y();
      out[2] = a.z();
    } else {
      out[0] += a.x();
      out[1] += a.y();
      out[2] += a.z();
    }
  }
}

// The columns of a free or ball joint (never coupled, so always written):
// d x / d r = -[x - anchor]x W, W the world angular velocity per unit
// rotation-vector rate: columns W_k x (x - anchor). A free joint first has its
// three translation columns (identity). Columns lie `stride` apart.
HB_KINEMATICS_INLINE void RotationColumns(const Eigen::Matrix3d& w, const Eigen::Vector3d& anchor,
                                          bool free, const double* xs, const int* element,
                                          const int* dest, int n, int stride, double* jq) {
  const int shift = free ? 3 : 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d(xs + element[i]) - anchor;
    double* out = jq + dest[i];
    for (int k = 0; k < shift; ++k) {
      double* o = out + stride * k;
      o[0] = k == 0 ? 1.0 : 0.0;
      o[1] = k == 1 ? 1.0 : 0.0;
      o[2] = k == 2 ? 1.0 : 0.0;
    }
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d v = w.col(k).cross(d);
      double* o = out + stride * (shift + k);
      o[0] = v.x();
      o[1] = v.y();
      o[2] = v.z();
    }
  }
}

}  // namespace

void KinematicModel::Jacobian(const double* coordinates, const double* scales, JacobianForm form,
                              KinematicsResult* r) const {
  const int nm = num_markers();
  const int ld = 3 * nm;  // column-major leading dimension of the dense matrices
  const bool dense = form == JacobianForm::kDense;
  // Entries outside the dependency lists are zeroed only when the dense matrix
  // is (re)sized; the others are written on every call.
  double* jq_data;
  int stride;  // distance between the columns of one joint (free / ball joints)
  if (dense) {
    if (r->dmarkers_dcoordinates.rows() != ld || r->dmarkers_dcoordinates.cols() != num_coordinates())
      r->dmarkers_dcoordinates.setZero(ld, num_coordinates());
    jq_data = r->dmarkers_dcoordinates.data();
    stride = ld;
  } else {
    r->dmarkers_dcoordinates_compact.resize(compact_offsets_.back());
    r->compact_offsets = compact_offsets_;
    jq_data = r->dmarkers_dcoordinates_compact.data();
    stride = 3;
  }
  r->dmarkers_dscales.resize(ld, num_scales());
  r->dmarker_doffset.resize(nm);

  // d value / d (independent coordinate) of each scalar joint through its couplings.
  double dvalue[256];
  std::vector<double> dvalue_heap;
  double* dv = dvalue;
  if (num_joints() > 256) {
    dvalue_heap.resize(num_joints());
    dv = dvalue_heap.data();
  }
  JointValueRates(r->frames, dv);
  CoordinateColumns(coordinates, dv, dense, stride, jq_data, r);
  ScaleColumns(scales, r);
}

void KinematicModel::JointValueRates(const KinematicFrames<double>& f, double* dv) const {
  for (int j = 0; j < num_joints(); ++j) dv[j] = 1.0;
  for (int c : coupling_order_) {
    const JointCoupling& k = couplings_[c];
    if (k.independent < 0) {
      dv[k.dependent] = 0.0;
      continue;
    }
    const double d = f.joint_value[k.independent] - joints_[k.independent].reference;
    const double* a = k.polycoef.data();
    dv[k.dependent] = (a[1] + d * (2 * a[2] + d * (3 * a[3] + d * 4 * a[4]))) * dv[k.independent];
  }
}

void KinematicModel::CoordinateColumns(const double* coordinates, const double* dv, bool dense,
                                       int stride, double* jq_data, KinematicsResult* r) const {
  // Joint by joint, each term into its precomputed place.
  const KinematicFrames<double>& f = r->frames;
  const double* xs = r->markers.data();  // row-major [M x 3]
  for (int j = 0; j < num_joints(); ++j) {
    const JointMarkerTerms& terms = joint_terms_[j];
    const int n = static_cast<int>(terms.marker_element.size());
    if (n == 0) continue;
    const int* element = terms.marker_element.data();
    const int* dest = dense ? terms.dense.data() : terms.compact.data();
    const KinematicJoint& joint = joints_[j];
    const JointKind kind = joint.kind;
    if (kind == JointKind::kHinge) {
      HingeColumns(f.joint_axis[j], f.joint_anchor[j], dv[j], xs, element, dest, n, terms.num_first,
                   jq_data);
    } else if (kind == JointKind::kSlide) {
      SlideColumns(f.joint_axis[j], dv[j], dest, n, terms.num_first, jq_data);
    } else {
      const bool free = kind == JointKind::kFree;
      const Eigen::Vector3d r_vec(coordinates + joint.coordinate + (free ? 3 : 0));
      const Eigen::Matrix3d w = free ? LeftJacobianSO3(r_vec)
                                     : Eigen::Matrix3d(f.joint_frame[j] * LeftJacobianSO3(r_vec));
      RotationColumns(w, f.joint_anchor[j], free, xs, element, dest, n, stride, jq_data);
    }
  }
}

void KinematicModel::ScaleColumns(const double* scales, KinematicsResult* r) const {
  // Positions are linear in each body scale, d x / d group = v * (the other
  // groups' scales of that body); each column summed in registers.
  const int nm = num_markers();
  const int ng = num_scales();
  const int ld = 3 * nm;
  const KinematicFrames<double>& f = r->frames;
  double* js_data = r->dmarkers_dscales.data();
  for (int mk = 0; mk < nm; ++mk) {
    const KinematicMarker& marker = markers_[mk];
    const Eigen::Matrix3d& rb = f.bodies[marker.body].rotation;
    r->dmarker_doffset[mk] = rb;
    const std::vector<ScaleEntry>& entries = marker_scale_entries_[mk];
    size_t e = 0;
    double* js = js_data + 3 * mk;
    for (int g = 0; g < ng; ++g, js += ld) {
      double a0 = 0.0, a1 = 0.0, a2 = 0.0;
      for (; e < entries.size() && entries[e].group == g; ++e) {
        const ScaleEntry& t = entries[e];
        Eigen::Vector3d v;
        switch (t.kind) {
          case ScaleTerm::kSite: v = rb * marker.pos; break;
          case ScaleTerm::kAnchorShift: v = f.anchor_shift[t.body]; break;
          default: v = f.body_offset[t.body]; break;
        }
        if (t.scale_body >= 0) {
          double factor = 1.0;
          for (int h : bodies_[t.scale_body].scale_groups)
            if (h != g) factor *= scales[h];
          v *= factor;
        }
        a0 += v.x();
        a1 += v.y();
        a2 += v.z();
      }
      js[0] = a0;
      js[1] = a1;
      js[2] = a2;
    }
  }
}

}  // namespace hb
