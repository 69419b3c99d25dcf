// Physical constants and unit conversions, stated once for every module.
// Angles are radians inside the libraries; degrees appear only at the edges (files, plots, flags
// named ..._deg), converted with these constants.
#ifndef ORIENTRACK_CORE_UNITS_H_
#define ORIENTRACK_CORE_UNITS_H_

namespace orientrack {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kRadToDeg = 180.0 / kPi;
// Standard gravity [m/s^2]: the accelerometer's 1 g.
constexpr double kStandardGravityMS2 = 9.80665;

}  // namespace orientrack

#endif  // ORIENTRACK_CORE_UNITS_H_
