// Sub-pixel peak of three samples at -1, 0, +1.
#pragma once

#include <algorithm>

namespace twintex {

// The vertex of the parabola through (-1, before), (0, at), (1, after), within [-0.5, 0.5];
// 0 when the three do not make a maximum (the parabola does not open downwards).
inline double ParabolaPeakOffset(double before, double at, double after) {
  const double den = before - 2 * at + after;
  return den < 0 ? std::clamp(0.5 * (before - after) / den, -0.5, 0.5) : 0.0;
}

}  // namespace twintex
