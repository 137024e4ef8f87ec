#pragma once

// The median of a set of numbers, as numpy.median: the middle value, or the
// mean of the two middle values for an even count. One implementation for
// every caller (triangulation weights, the temporal median filter, metrics,
// the end-to-end fit's robust scale), so that they agree to the last bit.

#include <algorithm>
#include <vector>

#include "core/error.h"

namespace hb {

// Reorders *values (std::nth_element). HB_CHECK-fails on an empty set.
inline double MedianInPlace(std::vector<double>* values) {
  HB_CHECK(!values->empty(), "Median of an empty set");
  const size_t n = values->size();
  const auto mid = values->begin() + n / 2;
  std::nth_element(values->begin(), mid, values->end());
  const double upper = *mid;
  if (n % 2 == 1) return upper;
  const double lower = *std::max_element(values->begin(), mid);
  return 0.5 * (lower + upper);
}

// The same on a copy.
inline double Median(std::vector<double> values) { return MedianInPlace(&values); }

}  // namespace hb
