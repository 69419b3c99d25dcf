// Flag parsing shared by the tools: gflags, with the project's exit statuses.
// gflags exits with status 1 on an unknown flag or a malformed value; the tools promise 2 for bad
// flags and 0 for --help, so parsing runs under an exit hook that turns gflags' exit into 2.
#ifndef ORIENTRACK_TOOLS_TOOL_FLAGS_H_
#define ORIENTRACK_TOOLS_TOOL_FLAGS_H_

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include <gflags/gflags.h>

#include "tools/cli.h"
#include "tools/interrupt.h"

namespace orientrack {

namespace detail {
inline bool& ParsingFlags() {
  static bool parsing = false;
  return parsing;
}
inline void ExitTwoWhileParsing() {
  if (ParsingFlags()) {
    std::fflush(stderr);
    _exit(kExitBadFlags);
  }
}
}  // namespace detail

// Parses flags; exits 0 after --help, 2 on bad flags or stray arguments. Installs the Ctrl-C
// handler. `source_file` restricts --help to flags defined in files whose path contains it.
inline void ParseToolFlags(const char* tool, const char* usage, const char* source_file, int* argc,
                           char*** argv) {
  gflags::SetUsageMessage(usage);
  gflags::SetVersionString("0.1.0");
  for (int i = 1; i < *argc; ++i) {
    const char* arg = (*argv)[i];
    if (std::strcmp(arg, "--help") == 0 || std::strcmp(arg, "-help") == 0 ||
        std::strcmp(arg, "-h") == 0) {
      gflags::ShowUsageWithFlagsRestrict(tool, source_file);
      std::exit(0);
    }
  }
  detail::ParsingFlags() = true;
  std::atexit(detail::ExitTwoWhileParsing);
  gflags::ParseCommandLineFlags(argc, argv, true);
  detail::ParsingFlags() = false;
  if (*argc > 1) {
    std::fprintf(stderr, "%s: error: unexpected argument '%s' (flags are --name=value)\n", tool,
                 (*argv)[1]);
    std::exit(kExitBadFlags);
  }
  InstallInterruptHandler();
}

// Runs a tool's body: an exception that escapes it (out of memory on a huge input, say) becomes
// one "tool: error: internal error: ..." line and exit status 1, never an abort.
template <typename Body>
int RunTool(const char* tool, Body&& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    return Fail(tool, std::string("internal error: ") + e.what());
  }
}

}  // namespace orientrack

#endif  // ORIENTRACK_TOOLS_TOOL_FLAGS_H_
