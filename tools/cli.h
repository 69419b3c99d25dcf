// What every command-line tool shares: how it fails, and how it shows progress.
// Exit status: 0 success, 1 bad input file or failed run, 2 bad flags, 130 interrupted.
#ifndef ORIENTRACK_TOOLS_CLI_H_
#define ORIENTRACK_TOOLS_CLI_H_

#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "io/parse_number.h"

namespace orientrack {

constexpr int kExitBadInput = 1;
constexpr int kExitBadFlags = 2;
// Stopped by Ctrl-C or SIGTERM (the shell's 128 + SIGINT); no output was written.
constexpr int kExitInterrupted = 130;

// "tool: interrupted; no output written" on stderr; returns kExitInterrupted.
inline int FailInterrupted(const char* tool) {
  std::fprintf(stderr, "%s: interrupted; no output written\n", tool);
  return kExitInterrupted;
}

// "tool: error: message" on stderr; returns kExitBadInput.
inline int Fail(const char* tool, const std::string& message) {
  std::fprintf(stderr, "%s: error: %s\n", tool, message.c_str());
  return kExitBadInput;
}

// "tool: error: --flag=value: rule" on stderr; returns kExitBadFlags.
inline int FailFlag(const char* tool, const std::string& flag, const std::string& value,
                    const std::string& rule) {
  std::fprintf(stderr, "%s: error: --%s=%s: %s\n", tool, flag.c_str(), value.c_str(), rule.c_str());
  return kExitBadFlags;
}

// Turns an options struct's IsValid() message "Struct::field = value: rule" into the flag's words
// "--field=value: rule", since flags carry the fields' names.
inline std::string OptionErrorAsFlag(const std::string& message) {
  const size_t scope = message.find("::");
  const size_t equals = message.find(" = ");
  if (scope == std::string::npos || equals == std::string::npos || equals < scope) return message;
  return "--" + message.substr(scope + 2, equals - scope - 2) + "=" + message.substr(equals + 3);
}

// An options struct's IsValid() message as the flag's words (OptionErrorAsFlag):
// "tool: error: --field=value: rule" on stderr; returns kExitBadFlags.
inline int FailOptions(const char* tool, const std::string& options_error) {
  std::fprintf(stderr, "%s: error: %s\n", tool, OptionErrorAsFlag(options_error).c_str());
  return kExitBadFlags;
}

// "a,b,,c" -> {"a", "b", "", "c"} (empty entries kept, so that callers can reject them);
// "" -> {}.
inline std::vector<std::string> SplitCommaList(const std::string& text) {
  std::vector<std::string> parts;
  if (text.empty()) return parts;
  size_t start = 0;
  while (true) {
    const size_t comma = text.find(',', start);
    parts.push_back(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) return parts;
    start = comma + 1;
  }
}

// "rx,ry,rz" -> three finite numbers (locale-independent, io/parse_number.h); false otherwise.
inline bool ParseVector3(const std::string& text, Eigen::Vector3d* vector) {
  const std::vector<std::string> parts = SplitCommaList(text);
  if (parts.size() != 3) return false;
  for (int i = 0; i < 3; ++i) {
    if (ParseDouble(parts[i], &(*vector)[i]) != NumberParse::kOk) return false;
  }
  return true;
}

}  // namespace orientrack

#endif  // ORIENTRACK_TOOLS_CLI_H_
