#pragma once

// The median of a set of numbers, as numpy.median: the middle value, or the
// mean of the two middle values for an even count. One implementation for
// every caller (triangulation weights, the temporal median filter, metrics,
// the end-to-end fit's robust scale), so that they agree to the last bit.

#include <algorithm>
#include <vector>

#include "core/error.h"

namespace hb {

// The median of values[0..n), reordering them: an insertion sort for n <= 8
// (the triangulation's per-camera weights of an 8-camera rig), std::nth_element
// otherwise; the value is the same either way. HB_CHECK-fails when n == 0.
inline double MedianInPlace(double* values, size_t n) {
  HB_CHECK(n > 0, "Median of an empty set");
  double* mid = values + n / 2;
  if (n <= 8) {
    for (size_t i = 1; i < n; ++i)  // insertion sort
      for (size_t k = i; k > 0 && values[k] < values[k - 1]; --k)
        std::swap(values[k], values[k - 1]);
    return n % 2 == 1 ? *mid : 0.5 * (*(mid - 1) + *mid);
  }
  std::nth_element(values, mid, values + n);
  const double upper = *mid;
  if (n % 2 == 1) return upper;
  const double lower = *std::max_element(values, mid);
  return 0.5 * (lower + upper);
}

// The same on a vector (reordered).
inline double MedianInPlace(std::vector<double>* values) {
  HB_CHECK(!values->empty(), "Median of an empty set");
  return MedianInPlace(values->data(), values->size());
}

// The same on a copy.
inline double Median(std::vector<double> values) { return MedianInPlace(&values); }

}  // namespace hb
