// Cancellation of long runs, passed in by the caller (like Ceres' IterationCallback): the
// libraries never read a process global. The tools wire it to their Ctrl-C handler
// (tools/interrupt.h); a library loop polls it and returns an "interrupted" error.
#ifndef ORIENTRACK_CORE_CANCELLATION_H_
#define ORIENTRACK_CORE_CANCELLATION_H_

#include <functional>

namespace orientrack {

// Returns true once the caller wants the work stopped. May be empty (never cancelled).
using CancelledCallback = std::function<bool()>;

inline bool IsCancelled(const CancelledCallback& cancelled) { return cancelled && cancelled(); }

}  // namespace orientrack

#endif  // ORIENTRACK_CORE_CANCELLATION_H_
