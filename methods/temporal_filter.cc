#include "methods/temporal_filter.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <limits>

#include "core/error.h"
#include "core/median.h"

namespace hb {

std::vector<double> MedianFilter(const std::vector<double>& values, const std::vector<bool>& valid,
                                 int window) {
  HB_CHECK(values.size() == valid.size(), "MedianFilter: ", values.size(), " values, ",
           valid.size(), " flags");
  HB_CHECK(window >= 1 && window % 2 == 1, "MedianFilter: window ", window,
           " must be odd and >= 1");
  std::vector<double> out = values;
  if (window == 1) return out;
  const int n = static_cast<int>(values.size());
  const int half = window / 2;
  std::vector<double> buffer;
  buffer.reserve(window);
  for (int t = 0; t < n; ++t) {
    if (!valid[t]) continue;
    // The nearest k valid samples on each side, k as large as both sides of
    // the window allow: symmetric about t, so a ramp passes unchanged next
    // to gaps and at the ends of the series too.
    int left = 0, right = 0;
    for (int s = t - 1; s >= std::max(0, t - half); --s) left += valid[s];
    for (int s = t + 1; s <= std::min(n - 1, t + half); ++s) right += valid[s];
    const int each_side = std::min(left, right);
    buffer.clear();
    buffer.push_back(values[t]);
    for (int s = t - 1, taken = 0; taken < each_side; --s) {
      if (!valid[s]) continue;
      buffer.push_back(values[s]);
      ++taken;
    }
    for (int s = t + 1, taken = 0; taken < each_side; ++s) {
      if (!valid[s]) continue;
      buffer.push_back(values[s]);
      ++taken;
    }
    out[t] = MedianInPlace(&buffer);
  }
  return out;
}

namespace {

// Calls fill(begin, end, left, right) for every run [begin, end) of invalid
// samples with valid neighbours left = begin - 1 and right = end and
// end - begin <= max_gap.
template <typename Fill>
int ForEachShortGap(const std::vector<bool>& valid, int max_gap, Fill fill) {
  const int n = static_cast<int>(valid.size());
  int count = 0;
  int t = 0;
  while (t < n && !valid[t]) ++t;  // leading run: no left neighbour
  while (t < n) {
    if (valid[t]) {
      ++t;
      continue;
    }
    const int begin = t;
    while (t < n && !valid[t]) ++t;
    if (t == n) break;  // trailing run: no right neighbour
    if (t - begin <= max_gap) {
      fill(begin, t, begin - 1, t);
      count += t - begin;
    }
  }
  return count;
}

}  // namespace

int InterpolateGaps(std::vector<double>* values, std::vector<bool>* valid, int max_gap,
                    std::vector<bool>* filled) {
  HB_CHECK(values->size() == valid->size(), "InterpolateGaps: ", values->size(), " values, ",
           valid->size(), " flags");
  HB_CHECK(max_gap >= 0, "InterpolateGaps: max_gap ", max_gap, " < 0");
  if (filled) filled->assign(values->size(), false);
  std::vector<bool> was_valid = *valid;
  return ForEachShortGap(was_valid, max_gap, [&](int begin, int end, int left, int right) {
    for (int t = begin; t < end; ++t) {
      const double a = static_cast<double>(t - left) / (right - left);
      (*values)[t] = (1 - a) * (*values)[left] + a * (*values)[right];
      (*valid)[t] = true;
      if (filled) (*filled)[t] = true;
    }
  });
}

int FilterTracks(Points3D* points, std::vector<bool>* usable, int window, int max_gap,
                 std::vector<double>* confidence, std::vector<bool>* filled) {
  const int T = points->num_frames();
  const int J = points->num_points();
  HB_CHECK(usable->size() == static_cast<size_t>(T) * J, "FilterTracks: ", usable->size(),
           " flags for ", T, " x ", J, " points");
  HB_CHECK(!confidence || confidence->size() == usable->size(), "FilterTracks: ",
           confidence->size(), " confidences for ", usable->size(), " points");
  if (filled) filled->assign(usable->size(), false);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  int count = 0;
  std::vector<double> series(T);
  std::vector<bool> valid(T);
  for (int j = 0; j < J; ++j) {
    for (int t = 0; t < T; ++t) valid[t] = (*usable)[static_cast<size_t>(t) * J + j];
    // Median per coordinate over the valid points.
    for (int k = 0; k < 3; ++k) {
      for (int t = 0; t < T; ++t) series[t] = valid[t] ? points->at(t, j)[k] : nan;
      series = MedianFilter(series, valid, window);
      for (int t = 0; t < T; ++t) points->at(t, j)[k] = series[t];
    }
    // Gaps: the same runs for the three coordinates and the confidence.
    count += ForEachShortGap(valid, max_gap, [&](int begin, int end, int left, int right) {
      for (int t = begin; t < end; ++t) {
        const double a = static_cast<double>(t - left) / (right - left);
        points->at(t, j) = (1 - a) * points->at(left, j) + a * points->at(right, j);
        const size_t i = static_cast<size_t>(t) * J + j;
        (*usable)[i] = true;
        if (filled) (*filled)[i] = true;
        if (confidence)
          (*confidence)[i] = (1 - a) * (*confidence)[static_cast<size_t>(left) * J + j] +
                             a * (*confidence)[static_cast<size_t>(right) * J + j];
      }
    });
    for (int t = 0; t < T; ++t)
      if (!(*usable)[static_cast<size_t>(t) * J + j]) points->at(t, j).setConstant(nan);
  }
  return count;
}

namespace {

// Mean marker speed (m per frame) at frame t over the markers usable at t and
// at its neighbours (central difference; one-sided at the ends); infinity when
// no marker qualifies.
double MarkerSpeed(const Points3D& tracks, const std::vector<bool>& usable, int t) {
  const int T = tracks.num_frames();
  const int M = tracks.num_points();
  const int a = std::max(0, t - 1);
  const int b = std::min(T - 1, t + 1);
  if (a == b) return std::numeric_limits<double>::infinity();
  double sum = 0;
  int n = 0;
  for (int m = 0; m < M; ++m) {
    if (!usable[static_cast<size_t>(t) * M + m] || !usable[static_cast<size_t>(a) * M + m] ||
        !usable[static_cast<size_t>(b) * M + m])
      continue;
    sum += (tracks.at(b, m) - tracks.at(a, m)).norm() / (b - a);
    ++n;
  }
  return n ? sum / n : std::numeric_limits<double>::infinity();
}

}  // namespace

std::vector<int> SelectStaticFrames(const Points3D& tracks, const std::vector<bool>& usable,
                                    int min_markers, int count, int spacing) {
  const int T = tracks.num_frames();
  const int M = tracks.num_points();
  std::vector<int> seen(T, 0);
  int most = 0;
  for (int t = 0; t < T; ++t) {
    for (int m = 0; m < M; ++m) seen[t] += usable[static_cast<size_t>(t) * M + m];
    most = std::max(most, seen[t]);
  }
  // Candidates: frames that see at least 90% as many markers as the best one
  // (and at least min_markers), ranked by mean marker speed.
  const int needed = std::max(min_markers, static_cast<int>(std::ceil(0.9 * most)));
  std::vector<std::pair<double, int>> ranked;
  for (int t = 0; t < T; ++t)
    if (seen[t] >= needed) ranked.push_back({MarkerSpeed(tracks, usable, t), t});
  std::sort(ranked.begin(), ranked.end());
  std::vector<int> chosen;
  for (const auto& [speed, t] : ranked) {
    if (static_cast<int>(chosen.size()) == count) break;
    bool far = true;
    for (int c : chosen) far = far && std::abs(c - t) >= spacing;
    if (far) chosen.push_back(t);
  }
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}


}  // namespace hb
