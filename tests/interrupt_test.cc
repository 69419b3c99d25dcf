#include "tools/interrupt.h"

#include <csignal>

#include <gtest/gtest.h>

#include "tools/cli.h"

namespace orientrack {
namespace {

TEST(Interrupt, SignalSetsTheFlag) {
  InstallInterruptHandler();
  EXPECT_FALSE(InterruptRequested());
  std::raise(SIGINT);
  EXPECT_TRUE(InterruptRequested());
}

TEST(Cli, InterruptedHasItsOwnExitStatus) {
  EXPECT_EQ(FailInterrupted("tool"), kExitInterrupted);
  EXPECT_NE(kExitInterrupted, kExitBadInput);
  EXPECT_NE(kExitInterrupted, kExitBadFlags);
}

}  // namespace
}  // namespace orientrack
