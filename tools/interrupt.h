// Ctrl-C for long runs: the handler only sets a flag; loops poll it, return an error, and the
// AtomicFileWriter destructors remove their temporary files. No partial outputs remain.
#ifndef ORIENTRACK_TOOLS_INTERRUPT_H_
#define ORIENTRACK_TOOLS_INTERRUPT_H_

namespace orientrack {

void InstallInterruptHandler();  // SIGINT and SIGTERM
bool InterruptRequested();

}  // namespace orientrack

#endif  // ORIENTRACK_TOOLS_INTERRUPT_H_
