#include "tools/interrupt.h"

#include <csignal>

namespace orientrack {
namespace {

volatile std::sig_atomic_t interrupt_requested = 0;

extern "C" void OnInterruptSignal(int /*signal*/) { interrupt_requested = 1; }

}  // namespace

void InstallInterruptHandler() {
  struct sigaction action {};
  action.sa_handler = &OnInterruptSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: blocking reads return EINTR so loops notice sooner
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool InterruptRequested() { return interrupt_requested != 0; }

}  // namespace orientrack
