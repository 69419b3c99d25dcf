// The camera clock's offset against the IMU's, before the joint solve, from rotation angles
// alone: each measured relative rotation between two frames (a verified pair) has an angle; the
// body trajectory turned by some angle between the pair's capture instants t - dt. The offset dt
// that makes the two agree best (a pseudo-Huber misfit, minimised on a grid, refined by a
// parabola through the best three points). Angles do not depend on R_body_camera, so the search
// needs no rig calibration; it needs motion whose speed varies (a constant turn rate leaves dt
// unobservable: the search then reports a flat misfit).
#ifndef ORIENTRACK_ESTIMATOR_TIME_OFFSET_SEARCH_H_
#define ORIENTRACK_ESTIMATOR_TIME_OFFSET_SEARCH_H_

#include <string>
#include <vector>

#include "core/recordings.h"

namespace orientrack {

struct MeasuredTurn {
  double t_a_s = 0.0;  // the two frames' timestamps on the camera clock [s], t_a < t_b
  double t_b_s = 0.0;
  double angle_rad = 0.0;  // the measured rotation angle between them, >= 0
};

struct TimeOffsetSearchOptions {
  double max_abs_offset_s = 0.3;  // searched over [-max, +max] [s], > 0. Default 0.3 s.
  double step_s = 1e-3;           // grid step [s], > 0, below max_abs_offset_s. Default 1 ms.
  // Pseudo-Huber scale of the angle misfit [rad], > 0: misfits beyond it count linearly (a wrong
  // pair, a frame in a gyro dropout). Default 2e-3 rad.
  double huber_rad = 2e-3;
  [[nodiscard]] bool IsValid(std::string* error) const;
};

struct TimeOffsetSearchResult {
  double time_offset_s = 0.0;  // camera timestamp minus the capture instant on the IMU clock
  int turns_used = 0;          // measured turns whose instants lay inside the body trajectory
  double misfit_at_best = 0.0;  // mean pseudo-Huber misfit per turn [rad]
  double misfit_at_zero = 0.0;
  // The best offset is the end of the searched range: no minimum inside it (the offset is larger,
  // or the motion does not show it).
  bool at_search_limit = false;
};

// False with *error on invalid options, a non-finite or reversed turn, or no turn inside the
// body trajectory at every searched offset.
[[nodiscard]] bool SearchTimeOffset(const Trajectory& body, const std::vector<MeasuredTurn>& turns,
                                    const TimeOffsetSearchOptions& options,
                                    TimeOffsetSearchResult* result, std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_ESTIMATOR_TIME_OFFSET_SEARCH_H_
