#include "methods/triangulation.h"

#include <Eigen/Geometry>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <thread>

#include "core/error.h"
#include "core/median.h"

namespace hb {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kHalfPi = 1.5707963267948966;

// A solved point in the conditioned world.
struct ConditionedSolution {
  PointStatus status = PointStatus::kTooFewViews;
  Eigen::Vector3d y = Eigen::Vector3d::Constant(kNaN);  // conditioned coordinates
  Eigen::Vector4d singular_values = Eigen::Vector4d::Zero();
  int num_views = 0;
};

// The two orthonormal rows of one view: u1, u2 span the plane orthogonal to
// the unit ray d, so u_k . (R Y + t) = 0 says "p_in_cam lies on the ray".
template <typename Matrix>
void AddViewRows(const ConditionedRig& rig, const TriangulationView& v, int row, Matrix* a) {
  const Eigen::Vector3d u1 = v.ray_in_cam.unitOrthogonal();
  const Eigen::Vector3d u2 = v.ray_in_cam.cross(u1);
  const Eigen::Matrix3d& R = rig.R(v.camera);
  const Eigen::Vector3d& t = rig.t_conditioned(v.camera);
  a->template block<1, 3>(row, 0) = v.weight * (u1.transpose() * R);
  (*a)(row, 3) = v.weight * u1.dot(t);
  a->template block<1, 3>(row + 1, 0) = v.weight * (u2.transpose() * R);
  (*a)(row + 1, 3) = v.weight * u2.dot(t);
}

// The weighted DLT in the conditioned world (see TriangulatePoint).
ConditionedSolution SolveConditioned(const ConditionedRig& rig,
                                     const std::vector<TriangulationView>& views,
                                     const DltThresholds& th) {
  HB_CHECK(th.min_views >= 2, "DltThresholds::min_views = ", th.min_views, " must be >= 2");
  ConditionedSolution out;

  // Which views count for the status checks.
  double max_weight = 0;
  for (const TriangulationView& v : views) {
    HB_CHECK(v.camera >= 0 && v.camera < rig.size(), "view of camera ", v.camera,
             " in a rig of ", rig.size());
    if (v.weight > 0) max_weight = std::max(max_weight, v.weight);
  }
  const double floor = th.relative_weight_floor * max_weight;
  auto counts = [&](const TriangulationView& v) { return v.weight > 0 && v.weight >= floor; };
  for (const TriangulationView& v : views) out.num_views += counts(v);
  if (out.num_views < th.min_views) return out;

  // Nearly parallel lines of sight leave the depth unconstrained. The sine of
  // the angle between the lines (not rays) is compared, so cameras facing
  // each other along one line are caught too.
  const double min_sin = std::sin(std::min(th.min_ray_angle_rad, kHalfPi));
  double max_sin = 0;
  for (size_t a = 0; a < views.size() && max_sin < min_sin; ++a) {
    if (!counts(views[a])) continue;
    const Eigen::Vector3d ra = rig.R(views[a].camera).transpose() * views[a].ray_in_cam;
    for (size_t b = a + 1; b < views.size(); ++b) {
      if (!counts(views[b])) continue;
      const Eigen::Vector3d rb = rig.R(views[b].camera).transpose() * views[b].ray_in_cam;
      max_sin = std::max(max_sin, ra.cross(rb).norm());
    }
  }
  if (max_sin < min_sin) {
    out.status = PointStatus::kDegenerate;
    return out;
  }

  // The smallest right singular vector of the stacked rows A is the point
  // (homogeneous): the eigenvector of the smallest eigenvalue of A^T A, whose
  // eigenvalues are the squared singular values. The 4x4 normal equations are
  // accumulated row by row (no 2N x 4 matrix) and solved by Eigen's
  // self-adjoint eigensolver, ~2x faster than a JacobiSVD of A; the point
  // differs from the SVD's by < 1e-9 m (tests/methods/triangulation_test.cc).
  Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
  for (const TriangulationView& v : views) {
    if (!(v.weight > 0)) continue;
    Eigen::Matrix<double, 2, 4> rows;
    AddViewRows(rig, v, 0, &rows);
    normal.noalias() += rows.transpose() * rows;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eigen(normal);
  const Eigen::Vector4d lambda = eigen.eigenvalues();  // ascending
  for (int k = 0; k < 4; ++k) out.singular_values(k) = std::sqrt(std::max(lambda(3 - k), 0.0));
  const Eigen::Vector4d h = eigen.eigenvectors().col(0);
  const Eigen::Vector4d& s = out.singular_values;
  if (!h.allFinite() || !(s(2) >= th.min_singular_value_ratio * s(0)) ||
      !(std::abs(h(3)) >= th.min_homogeneous_w)) {
    out.status = PointStatus::kDegenerate;
    return out;
  }
  const Eigen::Vector3d y = h.head<3>() / h(3);

  // The homogeneous sign is arbitrary; the depth along each counted ray is not.
  for (const TriangulationView& v : views) {
    if (!counts(v)) continue;
    const Eigen::Vector3d p = rig.R(v.camera) * y + rig.t_conditioned(v.camera);
    if (!(p.dot(v.ray_in_cam) > 0)) {
      out.status = PointStatus::kBehindCamera;
      return out;
    }
  }
  out.status = PointStatus::kValid;
  out.y = y;
  return out;
}

// What the two-view solve needs of one view, computed once per view rather
// than once per pair: the world ray r, the conditioned camera centre C, the
// projector I - r r^T and its product with C, and the squared weight.
struct PairView {
  Eigen::Vector3d ray;
  Eigen::Vector3d centre;
  Eigen::Matrix3d projector;
  Eigen::Vector3d projected_centre;
  double weight = 0;
  double weight_sq = 0;
};

PairView MakePairView(const ConditionedRig& rig, const TriangulationView& v) {
  PairView p;
  const Eigen::Matrix3d& R = rig.R(v.camera);
  p.ray = R.transpose() * v.ray_in_cam;
  // Conditioned camera centres: R Y + t = 0  <=>  Y = -R^T t.
  p.centre = -(R.transpose() * rig.t_conditioned(v.camera));
  p.projector = Eigen::Matrix3d::Identity() - p.ray * p.ray.transpose();
  p.projected_centre = p.projector * p.centre;
  p.weight = v.weight;
  p.weight_sq = v.weight * v.weight;
  return p;
}

// Inhomogeneous two-view DLT (H&Z 2004, 12.2, "inhomogeneous method") in the
// conditioned world. With the unit rows of AddViewRows, the residuals are the
// distances from Y to the two lines of sight, so the solution is the point
// closest to both rays: sum_i w_i^2 (I - r_i r_i^T) (Y - C_i) = 0 with r_i the
// world ray and C_i the conditioned camera centre, a 3x3 solve. It is ~40x
// cheaper than a 4x4 SVD, which matters because it runs for every pair.
// `min_sin` is sin(min(th.min_ray_angle_rad, pi/2)).
ConditionedSolution SolvePairConditioned(const PairView& a, const PairView& b,
                                         const DltThresholds& th, double min_sin) {
  ConditionedSolution out;
  const double max_weight = std::max(a.weight, b.weight);
  const double floor = th.relative_weight_floor * max_weight;
  out.num_views = (a.weight > 0 && a.weight >= floor) + (b.weight > 0 && b.weight >= floor);
  if (out.num_views < 2) return out;  // min_views applies to the point, not to a pair

  if (a.ray.cross(b.ray).norm() < min_sin) {
    out.status = PointStatus::kDegenerate;
    return out;
  }
  const Eigen::Matrix3d m = a.weight_sq * a.projector + b.weight_sq * b.projector;
  const Eigen::Vector3d rhs = a.weight_sq * a.projected_centre + b.weight_sq * b.projected_centre;
  const Eigen::Vector3d y = m.ldlt().solve(rhs);
  if (!y.allFinite()) {
    out.status = PointStatus::kDegenerate;
    return out;
  }
  if (!((y - a.centre).dot(a.ray) > 0) || !((y - b.centre).dot(b.ray) > 0)) {
    out.status = PointStatus::kBehindCamera;
    return out;
  }
  out.status = PointStatus::kValid;
  out.y = y;
  return out;
}

double MinSin(const DltThresholds& th) { return std::sin(std::min(th.min_ray_angle_rad, kHalfPi)); }

// Stages of RobustTriangulatePoint (hot: once per keypoint and frame; each
// is called once, inlined, and works on the caller's buffers).

// Buffers reused from point to point (per thread): this runs once per
// keypoint and frame, and allocation was a tenth of its time.
struct RobustScratch {
  std::vector<PairView> pair_views;
  std::vector<std::pair<int, int>> pairs;
  std::vector<Eigen::Vector3d> pair_points;
  std::vector<double> distances, sorted;
  std::vector<double> camera_pair_weights;  // [camera][its pairs], n - 1 slots each
  std::vector<int> camera_pair_counts;
  std::vector<TriangulationView> weighted;
};

// The number of views the all-view DLT counts (weight > 0 and at least
// relative_weight_floor of the largest).
inline __attribute__((always_inline)) int CountedViews(const std::vector<TriangulationView>& views,
                                                       const DltThresholds& th) {
  double max_weight = 0;
  for (const TriangulationView& v : views) max_weight = std::max(max_weight, v.weight);
  int counted = 0;
  for (const TriangulationView& v : views)
    counted += v.weight > 0 && v.weight >= th.relative_weight_floor * max_weight;
  return counted;
}

// 1. Pairwise DLTs, in the conditioned world: the valid pairs and their
// points into sc->pairs and sc->pair_points, the counts into out. True when
// a pair failed with its point behind a camera.
inline __attribute__((always_inline)) bool SolvePairs(const ConditionedRig& rig,
                                                      const std::vector<TriangulationView>& views,
                                                      const DltThresholds& th, RobustScratch* sc,
                                                      RobustTriangulationResult* out) {
  const int n = static_cast<int>(views.size());
  sc->pair_views.clear();
  for (const TriangulationView& v : views) {
    HB_CHECK(v.camera >= 0 && v.camera < rig.size(), "view of camera ", v.camera,
             " in a rig of ", rig.size());
    sc->pair_views.push_back(MakePairView(rig, v));
  }
  const double min_sin = MinSin(th);
  sc->pairs.clear();
  sc->pair_points.clear();
  bool any_behind = false;
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if (!(views[a].weight > 0 && views[b].weight > 0)) continue;
      ++out->num_pairs;
      const ConditionedSolution s =
          SolvePairConditioned(sc->pair_views[a], sc->pair_views[b], th, min_sin);
      if (s.status == PointStatus::kValid) {
        sc->pairs.emplace_back(a, b);
        sc->pair_points.push_back(s.y);
      } else if (s.status == PointStatus::kBehindCamera) {
        any_behind = true;
      }
    }
  }
  out->num_valid_pairs = static_cast<int>(sc->pairs.size());
  return any_behind;
}

// 2. Geometric median of the pairwise points (conditioned units), each
// point's distance to it into sc->distances; returns sigma (conditioned
// units), which out also gets in metres.
inline __attribute__((always_inline)) double PairSpread(const ConditionedRig& rig,
                                                        const RobustParams& params,
                                                        RobustScratch* sc,
                                                        RobustTriangulationResult* out) {
  // 1e-8 rig scales (~10 nm): far below any sigma, and half the iterations of 1e-10.
  const GeometricMedianResult median = GeometricMedian(sc->pair_points, {}, 1e-8, 200);
  out->median_iterations = median.iterations;
  out->median_converged = median.converged;
  sc->distances.resize(sc->pairs.size());
  for (size_t k = 0; k < sc->pairs.size(); ++k)
    sc->distances[k] = (sc->pair_points[k] - median.median).norm();
  double sigma = params.sigma_m / rig.scale_m();
  if (params.spread_factor > 0) {
    sc->sorted = sc->distances;
    sigma = std::max(sigma, params.spread_factor * MedianInPlace(&sc->sorted));
  }
  out->sigma_m = sigma * rig.scale_m();
  return sigma;
}

// 3.-4. Pair weights, then per camera the median of its pairs' weights into
// out->camera_weights, and the views reweighted by them into sc->weighted.
inline __attribute__((always_inline)) void WeighCameras(const std::vector<TriangulationView>& views,
                                                        double sigma, RobustScratch* sc,
                                                        RobustTriangulationResult* out) {
  const int n = static_cast<int>(views.size());
  const std::vector<std::pair<int, int>>& pairs = sc->pairs;
  const int slots = std::max(n - 1, 1);
  sc->camera_pair_weights.resize(static_cast<size_t>(n) * slots);
  sc->camera_pair_counts.assign(n, 0);
  auto add_weight = [&](int camera, double w) {
    sc->camera_pair_weights[static_cast<size_t>(camera) * slots +
                            sc->camera_pair_counts[camera]++] = w;
  };
  for (size_t k = 0; k < pairs.size(); ++k) {
    const double d = sc->distances[k] / sigma;
    const double w = std::exp(-d * d);
    add_weight(pairs[k].first, w);
    add_weight(pairs[k].second, w);
  }
  std::vector<TriangulationView>& weighted = sc->weighted;
  weighted = views;
  for (int c = 0; c < n; ++c) {
    const int count = sc->camera_pair_counts[c];
    out->camera_weights[c] =
        count == 0 ? 0.0
                   : MedianInPlace(sc->camera_pair_weights.data() + static_cast<size_t>(c) * slots,
                                   count);
    weighted[c].weight = views[c].weight * out->camera_weights[c];
  }
}

}  // namespace

// ---------------------------------------------------------------------------
// ConditionedRig
// ---------------------------------------------------------------------------

ConditionedRig::ConditionedRig(const Rig& rig) {
  const int n = static_cast<int>(rig.size());
  std::vector<Eigen::Vector3d> centres(n);
  centre_in_world_.setZero();
  for (int c = 0; c < n; ++c) {
    centres[c] = rig[c].CenterInWorld();
    centre_in_world_ += centres[c];
  }
  if (n > 0) centre_in_world_ /= n;
  double sum_sq = 0;
  for (const Eigen::Vector3d& p : centres) sum_sq += (p - centre_in_world_).squaredNorm();
  scale_m_ = n > 0 ? std::sqrt(sum_sq / n) : 0;
  if (!(scale_m_ > 1e-9)) scale_m_ = 1;  // all cameras at one place: nothing to scale by
  // p_in_cam = R (s Y + c) + t = s (R Y + (R c + t) / s).
  cameras_.resize(n);
  for (int c = 0; c < n; ++c) {
    const RigidTransform& T = rig[c].cam_from_world();
    cameras_[c].R = T.R();
    cameras_[c].t = (T.R() * centre_in_world_ + T.t()) / scale_m_;
  }
}

// ---------------------------------------------------------------------------
// DLT, geometric median, robust scheme
// ---------------------------------------------------------------------------

TriangulationResult TriangulatePoint(const ConditionedRig& rig,
                                     const std::vector<TriangulationView>& views,
                                     const DltThresholds& thresholds) {
  const ConditionedSolution s = SolveConditioned(rig, views, thresholds);
  TriangulationResult out;
  out.status = s.status;
  out.singular_values = s.singular_values;
  out.num_views = s.num_views;
  if (s.status == PointStatus::kValid) out.point_in_world = rig.ToWorld(s.y);
  return out;
}

TriangulationResult TriangulatePair(const ConditionedRig& rig, const TriangulationView& a,
                                    const TriangulationView& b, const DltThresholds& thresholds) {
  HB_CHECK(a.camera >= 0 && a.camera < rig.size() && b.camera >= 0 && b.camera < rig.size());
  const ConditionedSolution s =
      SolvePairConditioned(MakePairView(rig, a), MakePairView(rig, b), thresholds, MinSin(thresholds));
  TriangulationResult out;
  out.status = s.status;
  out.num_views = s.num_views;
  if (s.status == PointStatus::kValid) out.point_in_world = rig.ToWorld(s.y);
  return out;
}

GeometricMedianResult GeometricMedian(const std::vector<Eigen::Vector3d>& points,
                                      const std::vector<double>& weights, double tolerance,
                                      int max_iterations) {
  GeometricMedianResult out;
  if (points.empty()) return out;
  HB_CHECK(weights.empty() || weights.size() == points.size());
  auto w = [&](size_t i) { return weights.empty() ? 1.0 : weights[i]; };
  double sum_w = 0;
  Eigen::Vector3d y = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < points.size(); ++i) {
    HB_CHECK(w(i) >= 0, "negative weight ", w(i));
    sum_w += w(i);
    y += w(i) * points[i];
  }
  HB_CHECK(sum_w > 0, "weights sum to ", sum_w);
  y /= sum_w;
  // Points closer than this to the iterate count as coinciding with it.
  const double coincide = 1e-3 * tolerance;
  for (out.iterations = 0; out.iterations < max_iterations;) {
    ++out.iterations;
    Eigen::Vector3d num = Eigen::Vector3d::Zero();
    Eigen::Vector3d pull = Eigen::Vector3d::Zero();  // Vardi-Zhang R(y)
    double den = 0;
    double eta = 0;  // weight sitting on the iterate
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d diff = points[i] - y;
      const double d = diff.norm();
      if (d <= coincide) {
        eta += w(i);
        continue;
      }
      num += (w(i) / d) * points[i];
      pull += (w(i) / d) * diff;
      den += w(i) / d;
    }
    if (den == 0) {  // every point is on the iterate
      out.converged = true;
      break;
    }
    Eigen::Vector3d next = num / den;
    if (eta > 0) {
      // Vardi & Zhang 2000: the iterate is the median when the pull of the
      // other points does not exceed the weight on it.
      const double r = pull.norm();
      if (r <= eta) {
        out.converged = true;
        break;
      }
      next = (1 - eta / r) * next + (eta / r) * y;
    }
    const double step = (next - y).norm();
    y = next;
    if (step < tolerance) {
      out.converged = true;
      break;
    }
  }
  out.median = y;
  return out;
}

RobustTriangulationResult RobustTriangulatePoint(const ConditionedRig& rig,
                                                 const std::vector<TriangulationView>& views,
                                                 const RobustParams& params) {
  HB_CHECK(params.sigma_m > 0, "sigma_m = ", params.sigma_m);
  HB_CHECK(params.spread_factor >= 0, "spread_factor = ", params.spread_factor);
  RobustTriangulationResult out;
  const int n = static_cast<int>(views.size());
  out.camera_weights.assign(n, 0.0);

  // Too few views: report it from the all-view DLT's count (no pairs needed).
  const int counted = CountedViews(views, params.thresholds);
  if (counted < params.thresholds.min_views) {
    out.final.num_views = counted;
    return out;
  }

  thread_local RobustScratch scratch;
  RobustScratch& sc = scratch;
  const bool any_behind = SolvePairs(rig, views, params.thresholds, &sc, &out);
  if (sc.pairs.empty()) {
    out.final.status = any_behind ? PointStatus::kBehindCamera : PointStatus::kDegenerate;
    return out;
  }
  const double sigma = PairSpread(rig, params, &sc, &out);
  WeighCameras(views, sigma, &sc, &out);

  // 5. Final confidence- and camera-weighted DLT.
  out.final = TriangulatePoint(rig, sc.weighted, params.thresholds);
  if (out.final.status == PointStatus::kValid) {
    double sum = 0;
    for (int c = 0; c < n; ++c) sum += out.camera_weights[c] * views[c].weight;
    out.confidence = std::clamp(sum / n, 0.0, 1.0);
  }
  return out;
}

// ---------------------------------------------------------------------------
// Plugin plumbing
// ---------------------------------------------------------------------------

void CheckTriangulationInput(const MethodInput& input, const std::string& method) {
  if (!input.observations) HB_THROW(method, ": no observations given");
  if (!input.rig) HB_THROW(method, ": no camera rig given");
  const Rig& rig = *input.rig;
  const Observations2D& obs = *input.observations;
  if (rig.size() < 2)
    HB_THROW(method, ": the rig has ", rig.size(),
             " camera(s); triangulation needs at least 2");
  if (static_cast<int>(rig.size()) != obs.num_cameras())
    HB_THROW(method, ": the rig has ", rig.size(), " cameras but the observations have ",
             obs.num_cameras(), "; they must match (same cameras, same order)");
  obs.Validate(method + ": observations");
  // A lens model that cannot unproject at all is a configuration error, not a
  // per-point outcome: try each camera once at its image centre.
  for (size_t c = 0; c < rig.size(); ++c) {
    try {
      rig[c].Unproject({0.5 * (rig[c].width() - 1), 0.5 * (rig[c].height() - 1)});
    } catch (const Error& e) {
      HB_THROW(method, ": camera ", c, " ('", rig[c].name(), "') cannot be used: ", e.what());
    }
  }
}

void GatherViews(const Observations2D& observations, const Rig& rig, int t, int j,
                 double min_confidence, std::vector<TriangulationView>* views) {
  views->clear();
  for (int c = 0; c < observations.num_cameras(); ++c) {
    const Detection2D& d = observations.at(t, c, j);
    if (d.IsMissing() || d.confidence < min_confidence) continue;
    TriangulationView v;
    v.camera = c;
    try {
      v.ray_in_cam = rig[c].Unproject({d.u, d.v});
    } catch (const Error&) {
      continue;  // this pixel has no ray (e.g. far outside the lens model's domain)
    }
    v.weight = d.confidence;
    views->push_back(v);
  }
}

int ResolveNumThreads(int num_threads) {
  if (num_threads > 0) return num_threads;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

void ParallelForFrames(int num_frames, int num_threads,
                       const std::function<void(int begin, int end)>& body) {
  if (num_frames <= 0) return;
  const int n = std::min(ResolveNumThreads(num_threads), num_frames);
  if (n == 1) {
    body(0, num_frames);
    return;
  }
  std::vector<std::exception_ptr> errors(n);
  std::vector<std::thread> threads;
  threads.reserve(n);
  for (int b = 0; b < n; ++b) {
    const int begin = static_cast<int>(static_cast<int64_t>(num_frames) * b / n);
    const int end = static_cast<int>(static_cast<int64_t>(num_frames) * (b + 1) / n);
    threads.emplace_back([&body, &errors, b, begin, end] {
      try {
        body(begin, end);
      } catch (...) {
        errors[b] = std::current_exception();
      }
    });
  }
  for (std::thread& th : threads) th.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

Reconstruction TriangulateAllPoints(const MethodInput& input, const std::string& method,
                                    double min_confidence, int num_threads,
                                    const PointTriangulator& triangulate) {
  const auto start = std::chrono::steady_clock::now();
  CheckTriangulationInput(input, method);
  const Observations2D& obs = *input.observations;
  const Rig& rig = *input.rig;
  const int num_frames = obs.num_frames();
  const int num_points = obs.num_keypoints();

  Reconstruction out;
  out.keypoints_in_world = Points3D(num_frames, num_points);
  const size_t total = static_cast<size_t>(num_frames) * num_points;
  out.point_status.assign(total, PointStatus::kTooFewViews);
  out.point_confidence.assign(total, 0.0);
  // Per-frame counters, summed in frame order afterwards.
  std::vector<int> iterations(num_frames, 0);
  std::vector<uint8_t> converged(num_frames, 1);

  ParallelForFrames(num_frames, num_threads, [&](int begin, int end) {
    std::vector<TriangulationView> views;
    for (int t = begin; t < end; ++t) {
      for (int j = 0; j < num_points; ++j) {
        GatherViews(obs, rig, t, j, min_confidence, &views);
        const PointEstimate e = triangulate(views);
        const size_t k = static_cast<size_t>(t) * num_points + j;
        out.point_status[k] = e.status;
        iterations[t] += e.iterations;
        if (!e.converged) converged[t] = 0;
        if (e.status == PointStatus::kValid) {
          out.keypoints_in_world.at(t, j) = e.point_in_world;
          out.point_confidence[k] = e.confidence;
        }
      }
    }
  });

  for (int t = 0; t < num_frames; ++t) out.summary.iterations += iterations[t];
  out.summary.converged = std::all_of(converged.begin(), converged.end(),
                                      [](uint8_t c) { return c != 0; });
  out.summary.message = method + ": " + StatusCounts(out.point_status);
  out.summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

std::string StatusCounts(const std::vector<PointStatus>& status) {
  int counts[6] = {0, 0, 0, 0, 0, 0};
  for (PointStatus s : status) {
    const int k = static_cast<int>(s);
    if (k >= 0 && k < 6) ++counts[k];
  }
  std::string out;
  const PointStatus order[] = {PointStatus::kValid, PointStatus::kTooFewViews,
                               PointStatus::kDegenerate, PointStatus::kBehindCamera};
  for (PointStatus s : order) {
    if (!out.empty()) out += ", ";
    out += StrCat(PointStatusName(s), " ", counts[static_cast<int>(s)]);
  }
  return StrCat(out, " of ", status.size(), " points");
}

}  // namespace hb
