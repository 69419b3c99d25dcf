// Branch-light float arctangents for the per-pixel inner loops (the library's are ~10x slower and
// block vectorisation). Max error 1e-6 rad (Abramowitz & Stegun 4.4.49, |error| <= 2e-8 rad on
// [-1, 1], plus float rounding): a thousandth of a camera pixel.
#ifndef ORIENTRACK_CAMERA_FAST_MATH_H_
#define ORIENTRACK_CAMERA_FAST_MATH_H_

#include <cmath>

namespace orientrack::camera::detail {

constexpr float kPiF = 3.14159265358979323846f;

// atan(t) for |t| <= 1.
inline float AtanUnit(float t) {
  const float t2 = t * t;
  float p = -0.0040540580f;
  p = p * t2 + 0.0218612288f;
  p = p * t2 - 0.0559098861f;
  p = p * t2 + 0.0964200441f;
  p = p * t2 - 0.1390853351f;
  p = p * t2 + 0.1994653599f;
  p = p * t2 - 0.3332985605f;
  p = p * t2 + 0.9999993329f;
  return p * t;
}

// atan2(y, x) in (-pi, pi]; 0 for (0, 0).
// Written as selects (no branches, no conditional division) so that loops over it vectorise.
inline float FastAtan2(float y, float x) {
  const float ax = std::fabs(x);
  const float ay = std::fabs(y);
  const float hi = ax > ay ? ax : ay;
  const float lo = ax > ay ? ay : ax;
  const float t = lo / (hi > 1e-30f ? hi : 1e-30f);
  float angle = AtanUnit(t);
  angle = ay > ax ? 0.5f * kPiF - angle : angle;
  angle = x < 0.0f ? kPiF - angle : angle;
  return y < 0.0f ? -angle : angle;
}

}  // namespace orientrack::camera::detail

#endif  // ORIENTRACK_CAMERA_FAST_MATH_H_
