#include "synthetic/occlusion.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace hb {

void MjModelDeleter::operator()(mjModel* m) const { mj_deleteModel(m); }
void MjDataDeleter::operator()(mjData* d) const { mj_deleteData(d); }

MjModelPtr LoadMjcf(const std::string& path) {
  return MjModelPtr(LoadMjcfFile(path, "MJCF file"));
}

std::vector<int> SiteIds(const mjModel* model, const std::vector<std::string>& site_names) {
  std::vector<int> ids;
  for (const std::string& name : site_names) {
    const int id = mj_name2id(model, mjOBJ_SITE, name.c_str());
    if (id < 0) {
      std::vector<std::string> known;
      for (int s = 0; s < model->nsite; ++s) {
        const char* n = mj_id2name(model, mjOBJ_SITE, s);
        if (n) known.push_back(n);
      }
      HB_THROW(UnknownNameMessage("site", name, known));
    }
    ids.push_back(id);
  }
  return ids;
}

void OcclusionOptions::Check() const {
  Fields().Check(*this);
  for (int g : geom_groups)
    if (g < 0 || g >= mjNGROUP)
      HB_THROW("OcclusionOptions::geom_groups contains ", g,
               ". Violated constraint: 0 <= group < ", mjNGROUP);
}

const OptionFields<OcclusionOptions>& OcclusionOptions::Fields() {
  using O = OcclusionOptions;
  static const auto* f =
      &(*new OptionFields<O>("OcclusionOptions"))
           .Add("tolerance_m", &O::tolerance_m, "m",
                "hits within this distance in front of the site do not count", Rule::NonNegative())
           .Add("skin_depth_m", &O::skin_depth_m, "m",
                "path through a geom containing the site allowed beyond the site's depth",
                Rule::NonNegative())
           .Add("geom_groups", &O::geom_groups, "", "MuJoCo geom groups whose geoms occlude");
  return *f;
}

namespace {

// Depth of a point inside a primitive geom (distance to its surface; for an
// ellipsoid the lower bound (1 - k) min(radii), k = |p / radii|), or -1 when
// the point is outside. p in the geom frame.
double DepthInside(int type, const mjtNum* size, const Eigen::Vector3d& p) {
  switch (type) {
    case mjGEOM_SPHERE:
      return size[0] - p.norm();
    case mjGEOM_CAPSULE: {
      const double z = std::clamp(p.z(), -size[1], size[1]);
      return size[0] - (p - Eigen::Vector3d(0, 0, z)).norm();
    }
    case mjGEOM_CYLINDER:
      return std::min(size[0] - std::hypot(p.x(), p.y()), size[1] - std::abs(p.z()));
    case mjGEOM_BOX:
      return std::min({size[0] - std::abs(p.x()), size[1] - std::abs(p.y()),
                       size[2] - std::abs(p.z())});
    case mjGEOM_ELLIPSOID: {
      const double k = std::sqrt(std::pow(p.x() / size[0], 2) + std::pow(p.y() / size[1], 2) +
                                 std::pow(p.z() / size[2], 2));
      return k < 1 ? (1 - k) * std::min({size[0], size[1], size[2]}) : -1;
    }
    default:
      return -1;  // planes: a surface, never "contains" a site
  }
}

}  // namespace

OcclusionChecker::OcclusionChecker(const mjModel* model, const std::vector<int>& site_ids,
                                   const OcclusionOptions& options)
    : OcclusionChecker(model, site_ids, {}, {}, {}, options) {}

namespace {
std::vector<OcclusionPoint> SitePoints(const std::vector<int>& site_ids) {
  std::vector<OcclusionPoint> points;
  for (int id : site_ids) points.push_back({id, -1});
  return points;
}
}  // namespace

std::vector<OcclusionPoint> OcclusionPoints(const mjModel* model,
                                            const std::vector<MarkerMapEntry>& markers) {
  std::vector<OcclusionPoint> points;
  for (const MarkerMapEntry& e : markers) {
    if (e.body.empty()) {
      points.push_back({SiteIds(model, {e.site})[0], -1});
      continue;
    }
    const int b = mj_name2id(model, mjOBJ_BODY, e.body.c_str());
    if (b < 0) {
      std::vector<std::string> known;
      for (int i = 1; i < model->nbody; ++i)
        if (const char* n = mj_id2name(model, mjOBJ_BODY, i)) known.push_back(n);
      HB_THROW("keypoint '", e.keypoint, "': ", UnknownNameMessage("body", e.body, known));
    }
    points.push_back({-1, b});
  }
  return points;
}

OcclusionChecker::OcclusionChecker(const mjModel* model, const std::vector<int>& site_ids,
                                   const std::vector<ScaleGroupSpec>& scale_groups,
                                   const std::vector<double>& scales,
                                   const std::vector<double>& marker_offsets_m,
                                   const OcclusionOptions& options)
    : OcclusionChecker(model, SitePoints(site_ids), scale_groups, scales, marker_offsets_m,
                       options) {}

namespace {

// Stages of the OcclusionChecker constructor.

// Body scales: product over the groups listing the body (as core/kinematics.h).
std::vector<double> BodyScales(const mjModel* m, const std::vector<ScaleGroupSpec>& scale_groups,
                               const std::vector<double>& scales) {
  std::vector<double> body_scale(m->nbody, 1.0);
  for (size_t g = 0; g < scale_groups.size(); ++g) {
    if (!(scales[g] > 0) || !std::isfinite(scales[g]))
      HB_THROW("OcclusionChecker: scale of group '", scale_groups[g].name, "' = ", scales[g],
               " must be positive and finite");
    for (const std::string& body : scale_groups[g].bodies) {
      const int b = mj_name2id(m, mjOBJ_BODY, body.c_str());
      if (b < 0) {
        std::vector<std::string> known;
        for (int i = 1; i < m->nbody; ++i)
          if (const char* n = mj_id2name(m, mjOBJ_BODY, i)) known.push_back(n);
        HB_THROW("OcclusionChecker: scale group '", scale_groups[g].name, "': ",
                 UnknownNameMessage("body", body, known));
      }
      body_scale[b] *= scales[g];
    }
  }
  return body_scale;
}

// Scales the copied model by body: children's offsets scale with the parent;
// sites, joint anchors and geoms with their own body. An occluding geom
// (in `geom_groups`) that is a mesh or height field is an error.
void ScaleModel(const std::vector<double>& body_scale, const std::vector<int>& geom_groups,
                mjModel* m) {
  for (int b = 1; b < m->nbody; ++b) {
    const double s = body_scale[m->body_parentid[b]];
    for (int k = 0; k < 3; ++k) m->body_pos[3 * b + k] *= s;
  }
  for (int i = 0; i < m->nsite; ++i) {
    const double s = body_scale[m->site_bodyid[i]];
    for (int k = 0; k < 3; ++k) m->site_pos[3 * i + k] *= s;
  }
  for (int j = 0; j < m->njnt; ++j) {
    const double s = body_scale[m->jnt_bodyid[j]];
    for (int k = 0; k < 3; ++k) m->jnt_pos[3 * j + k] *= s;
  }
  for (int g = 0; g < m->ngeom; ++g) {
    const double s = body_scale[m->geom_bodyid[g]];
    const bool occludes =
        std::find(geom_groups.begin(), geom_groups.end(), m->geom_group[g]) != geom_groups.end();
    if (occludes && (m->geom_type[g] == mjGEOM_MESH || m->geom_type[g] == mjGEOM_HFIELD)) {
      const char* n = mj_id2name(m, mjOBJ_GEOM, g);
      HB_THROW("OcclusionChecker: geom '", n ? n : std::to_string(g),
               "' is a mesh or height field; occlusion rays support primitive geoms only");
    }
    for (int k = 0; k < 3; ++k) {
      m->geom_pos[3 * g + k] *= s;
      m->geom_size[3 * g + k] *= s;
    }
    m->geom_rbound[g] *= s;
  }
}

}  // namespace

OcclusionChecker::OcclusionChecker(const mjModel* model, const std::vector<OcclusionPoint>& points,
                                   const std::vector<ScaleGroupSpec>& scale_groups,
                                   const std::vector<double>& scales,
                                   const std::vector<double>& marker_offsets_m,
                                   const OcclusionOptions& options)
    : options_(options) {
  options.Check();
  HB_CHECK(model != nullptr);
  for (const OcclusionPoint& p : points) {
    if (p.site >= 0) {
      if (p.site >= model->nsite)
        HB_THROW("OcclusionChecker: site id ", p.site, " is not a site of the model (",
                 model->nsite, " sites)");
    } else if (p.body < 0 || p.body >= model->nbody) {
      HB_THROW("OcclusionChecker: keypoint ", site_ids_.size(), " is neither a site (id ", p.site,
               ") nor a body of the model (id ", p.body, ", ", model->nbody, " bodies)");
    }
    site_ids_.push_back(p.site);
    origin_bodies_.push_back(p.site >= 0 ? -1 : p.body);
    origin_offsets_.push_back(Eigen::Vector3d::Zero());
  }
  const std::vector<int>& site_ids = site_ids_;
  if (scale_groups.size() != scales.size())
    HB_THROW("OcclusionChecker: ", scale_groups.size(), " scale groups but ", scales.size(),
             " scales");
  if (!marker_offsets_m.empty() && marker_offsets_m.size() != 3 * site_ids.size())
    HB_THROW("OcclusionChecker: ", marker_offsets_m.size(), " marker offset numbers for ",
             site_ids.size(), " sites (expected 3 per site or none)");
  for (double v : marker_offsets_m)
    if (!std::isfinite(v)) HB_THROW("OcclusionChecker: marker offset ", v, " is not finite");

  model_.reset(mj_copyModel(nullptr, model));
  mjModel* m = model_.get();

  // The subject: its scales, then the marker offsets (moving a site, or kept
  // for a body-origin keypoint).
  ScaleModel(BodyScales(m, scale_groups, scales), options.geom_groups, m);
  for (size_t j = 0; j < site_ids.size() && !marker_offsets_m.empty(); ++j)
    for (int k = 0; k < 3; ++k) {
      if (site_ids[j] >= 0)
        m->site_pos[3 * site_ids[j] + k] += marker_offsets_m[3 * j + k];
      else
        origin_offsets_[j][k] = marker_offsets_m[3 * j + k];
    }

  // The compiler flags sites and geoms that sit at their body's frame (or its
  // inertial frame) so that mj_kinematics copies that frame and ignores
  // site_pos / geom_pos; after editing the positions, make it read them.
  std::fill(m->site_sameframe, m->site_sameframe + m->nsite, 0);
  std::fill(m->geom_sameframe, m->geom_sameframe + m->ngeom, 0);

  data_.reset(mj_makeData(m));
  for (int g = 0; g < m->ngeom; ++g) {
    const int group = m->geom_group[g];
    if (std::find(options.geom_groups.begin(), options.geom_groups.end(), group) !=
        options.geom_groups.end())
      geoms_.push_back(g);
  }
}

OcclusionChecker::~OcclusionChecker() = default;
OcclusionChecker::OcclusionChecker(OcclusionChecker&&) noexcept = default;
OcclusionChecker& OcclusionChecker::operator=(OcclusionChecker&&) noexcept = default;

void OcclusionChecker::ComputeFrame(const double* qpos,
                                    const std::vector<Eigen::Vector3d>& centers,
                                    uint8_t* occluded, std::vector<Eigen::Vector3d>* sites) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  std::copy(qpos, qpos + m->nq, d->qpos);
  mj_kinematics(m, d);
  const int J = num_sites();
  if (sites) sites->resize(J);
  for (int j = 0; j < J; ++j) {
    Eigen::Vector3d p;
    if (site_ids_[j] >= 0) {
      p = Eigen::Vector3d(d->site_xpos + 3 * site_ids_[j]);
    } else {
      // As mj_kinematics places a site: body position + body rotation * offset.
      const int b = origin_bodies_[j];
      mju_rotVecMat(p.data(), origin_offsets_[j].data(), d->xmat + 9 * b);
      p += Eigen::Vector3d(d->xpos + 3 * b);
    }
    if (sites) (*sites)[j] = p;
    for (size_t c = 0; c < centers.size(); ++c) {
      const Eigen::Vector3d& o = centers[c];
      Eigen::Vector3d dir = p - o;
      const double dist = dir.norm();
      uint8_t hidden = 0;
      if (!(dist > 0)) {
        occluded[c * J + j] = 0;
        continue;
      }
      dir /= dist;
      const double limit = dist - options_.tolerance_m;
      for (int g : geoms_) {
        // Bounding-sphere culling before the exact ray test.
        const Eigen::Vector3d w = Eigen::Vector3d(d->geom_xpos + 3 * g) - o;
        const double along = w.dot(dir);
        const double r = m->geom_rbound[g];
        if (m->geom_type[g] != mjGEOM_PLANE) {
          if (along + r < 0 || along - r > limit) continue;
          if (w.squaredNorm() - along * along > r * r) continue;
        }
        const mjtNum* mat = d->geom_xmat + 9 * g;
        const double x = mju_rayGeom(d->geom_xpos + 3 * g, mat, m->geom_size + 3 * g, o.data(),
                                     dir.data(), m->geom_type[g]);
        if (x < 0 || x >= limit) continue;
        // The site in the geom frame (geom_xmat is row-major geom-to-world).
        const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(mat);
        const Eigen::Vector3d local = R.transpose() * (p - Eigen::Vector3d(d->geom_xpos + 3 * g));
        const double depth = DepthInside(m->geom_type[g], m->geom_size + 3 * g, local);
        if (depth < 0 || dist - x > depth + options_.skin_depth_m) {
          hidden = 1;
          break;
        }
      }
      occluded[c * J + j] = hidden;
    }
  }
}

std::vector<uint8_t> OcclusionChecker::Compute(const std::vector<double>& qpos, int num_frames,
                                               const std::vector<Eigen::Vector3d>& centers) {
  const int nq = model_->nq;
  if (num_frames < 0 || qpos.size() != static_cast<size_t>(num_frames) * nq)
    HB_THROW("OcclusionChecker::Compute: ", qpos.size(), " qpos numbers for ", num_frames,
             " frames of nq = ", nq);
  const size_t C = centers.size(), J = site_ids_.size();
  std::vector<uint8_t> out(static_cast<size_t>(num_frames) * C * J, 0);
  for (int t = 0; t < num_frames; ++t)
    ComputeFrame(&qpos[static_cast<size_t>(t) * nq], centers, &out[t * C * J]);
  return out;
}

}  // namespace hb
