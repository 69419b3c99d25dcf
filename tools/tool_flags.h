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
// "--name" or "-name" (gflags takes both).
inline bool IsFlag(const char* arg, const char* name) {
  if (arg[0] != '-') return false;
  const char* rest = arg[1] == '-' ? arg + 2 : arg + 1;
  return std::strcmp(rest, name) == 0;
}

// The arguments with every --flagfile expanded (tools/flagfiles.cc: gflags would recurse without
// end on a file that includes itself, and skips a flagfile's mistakes, which on the command line
// are caught). Exits 2 naming the file on a bad flagfile.
void ExpandFlagfiles(const char* tool, int* argc, char*** argv);
}  // namespace detail

// The version every tool reports with --version.
constexpr char kToolVersion[] = "0.1.0";

// Parses flags; exits 2 on bad flags or stray arguments. Installs the Ctrl-C handler.
// Exits 0 after --help, -h or --helpshort (the tool's own flags: those defined in files whose
// path contains `source_file`), --helpfull (every flag, gflags' and glog's too), or --version
// ("tool 0.1.0" on stdout). gflags itself would exit 1 after these.
inline void ParseToolFlags(const char* tool, const char* usage, const char* source_file, int* argc,
                           char*** argv) {
  gflags::SetUsageMessage(usage);
  gflags::SetVersionString(kToolVersion);
  detail::ExpandFlagfiles(tool, argc, argv);
  for (int i = 1; i < *argc; ++i) {
    const char* arg = (*argv)[i];
    if (detail::IsFlag(arg, "help") || std::strcmp(arg, "-h") == 0 ||
        detail::IsFlag(arg, "helpshort")) {
      gflags::ShowUsageWithFlagsRestrict(tool, source_file);
      std::exit(0);
    }
    if (detail::IsFlag(arg, "helpfull")) {
      gflags::ShowUsageWithFlags(tool);
      std::exit(0);
    }
    if (detail::IsFlag(arg, "version")) {
      std::printf("%s %s\n", tool, kToolVersion);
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
