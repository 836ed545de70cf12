#pragma once
// Search in a sorted array of parameters (curve parameters s, sampled speed profiles) that costs
// O(1) for evenly spaced values: the first element greater than x, as std::upper_bound, found
// from a guess by linear interpolation between the ends and an exponential search around it.
// O(log n) in the worst case (very uneven spacing). Never allocates, never throws.

#include <algorithm>
#include <cstddef>

namespace teleop::core {

/// Index of the first of `values[0..count)` (sorted, non-decreasing, finite, count >= 1) that is
/// greater than `x`; `count` if none is (NaN too). Same answer as std::upper_bound.
inline std::size_t UpperBoundInterpolated(const double* values, std::size_t count, double x) {
  const double first = values[0];
  const double last = values[count - 1];
  if (x < first) return 0;
  if (!(x < last)) return count;  // x >= last.
  // Here first <= x < last, so last > first and the guess lies in [0, count - 1].
  const double position = (x - first) / (last - first) * static_cast<double>(count - 1);
  std::size_t guess = static_cast<std::size_t>(position);
  if (guess > count - 1) guess = count - 1;
  if (values[guess] <= x) {
    // values[low] <= x; gallop forward until values[high] > x (values[count - 1] > x holds).
    std::size_t low = guess;
    std::size_t step = 1;
    while (low + step < count && values[low + step] <= x) {
      low += step;
      step *= 2;
    }
    const std::size_t high = std::min(low + step, count - 1);
    return static_cast<std::size_t>(std::upper_bound(values + low + 1, values + high, x) - values);
  }
  // values[high] > x; gallop backward until values[low] <= x (values[0] <= x holds).
  std::size_t high = guess;
  std::size_t step = 1;
  while (high >= step && values[high - step] > x) {
    high -= step;
    step *= 2;
  }
  const std::size_t low = high >= step ? high - step : 0;
  return static_cast<std::size_t>(std::upper_bound(values + low, values + high, x) - values);
}

}  // namespace teleop::core
