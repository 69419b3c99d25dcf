// Flagfiles read by the tools themselves (tools/tool_flags.h, ExpandFlagfiles), as gflags reads
// them, so that a self-including file is an error and a flagfile's mistakes are caught.
#include <fnmatch.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#include <gflags/gflags.h>

#include "tools/cli.h"
#include "tools/tool_flags.h"

namespace orientrack {
namespace detail {
namespace {

// A --flagfile argument's path ("--flagfile=PATH", "-flagfile=PATH"), else nullptr.
const char* FlagfilePath(const std::string& arg) {
  for (const char* prefix : {"--flagfile=", "-flagfile="}) {
    if (arg.rfind(prefix, 0) == 0) return arg.c_str() + std::strlen(prefix);
  }
  return nullptr;
}

// Whether `name` (a program's base name) matches a gflags flagfile section line: program-name
// patterns (shell globs) separated by spaces.
bool SectionMatches(const std::string& line, const std::string& name) {
  size_t begin = 0;
  while (begin < line.size()) {
    const size_t end = std::min(line.find_first_of(" \t", begin), line.size());
    if (end > begin && fnmatch(line.substr(begin, end - begin).c_str(), name.c_str(), 0) == 0) {
      return true;
    }
    begin = end + 1;
  }
  return false;
}

// Appends the flags of flagfile `path` to *out, the flagfiles it names expanded in place, as
// gflags reads them: one flag per line (`--name=value`; a bool as `--name` or `--noname`; blank
// lines and lines starting with '#' skipped, surrounding spaces ignored); a line of program-name
// patterns (gflags' sections: `solve_trajectory stitch_*`) makes the flags after it, up to the
// next such line, apply only to the programs it names. Refused, false with *error naming the
// file and line: a line that is neither, a flag without its value (which would take the next
// line's flag as its value), an unreadable file, one that includes itself, nesting deeper than
// 16.
bool ExpandFlagfile(const std::string& path, const std::string& program,
                    std::vector<std::string>* stack, std::vector<std::string>* out,
                    std::string* error) {
  constexpr size_t kMaxDepth = 16;
  std::error_code ec;
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(path, ec);
  const std::string key = ec ? path : canonical.string();
  if (std::find(stack->begin(), stack->end(), key) != stack->end()) {
    *error = "--flagfile=" + path + ": includes itself (through --flagfile lines)";
    return false;
  }
  if (stack->size() >= kMaxDepth) {
    *error = "--flagfile=" + path + ": flagfiles nested deeper than " + std::to_string(kMaxDepth);
    return false;
  }
  if (std::filesystem::is_directory(path, ec)) {
    *error = "--flagfile=" + path + ": is a folder, not a file of flags";
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = "--flagfile=" + path + ": cannot read (" + std::strerror(errno) + ")";
    return false;
  }
  stack->push_back(key);
  bool applies = true;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const size_t last = line.find_last_not_of(" \t\r");
    const std::string text = line.substr(first, last - first + 1);
    const std::string where = path + ":" + std::to_string(number) + ": ";
    if (text[0] != '-') {
      constexpr char kNameCharacters[] =
          "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.*?[]- \t";
      if (text.find_first_not_of(kNameCharacters) != std::string::npos) {
        *error = where + "expected one flag per line (--name=value) or program names";
        return false;
      }
      applies = SectionMatches(text, program);
      continue;
    }
    if (!applies) continue;
    if (text.size() < 2 || text.find('\0') != std::string::npos) {
      *error = where + "expected one flag per line (--name=value)";
      return false;
    }
    if (text.find('=') == std::string::npos) {
      // Without a value: a bool (--name, --noname), else gflags would take the next argument.
      const std::string name = text.substr(text[1] == '-' ? 2 : 1);
      gflags::CommandLineFlagInfo info;
      const bool known = gflags::GetCommandLineFlagInfo(name.c_str(), &info);
      const bool negated = !known && name.rfind("no", 0) == 0 &&
                           gflags::GetCommandLineFlagInfo(name.substr(2).c_str(), &info);
      if ((known || negated) && info.type != "bool") {
        *error = where + text + " needs a value (" + text + "=VALUE)";
        return false;
      }
    }
    if (const char* nested = FlagfilePath(text)) {
      for (const std::string& file : SplitCommaList(nested)) {
        if (!ExpandFlagfile(file, program, stack, out, error)) return false;
      }
      continue;
    }
    out->push_back(text);
  }
  if (in.bad()) {
    *error = "--flagfile=" + path + ": read error";
    return false;
  }
  stack->pop_back();
  return true;
}

}  // namespace

void ExpandFlagfiles(const char* tool, int* argc, char*** argv) {
  static std::vector<std::string> expanded;
  static std::vector<char*> pointers;
  expanded.assign(1, (*argv)[0]);
  bool any = false;
  for (int i = 1; i < *argc; ++i) {
    std::string arg = (*argv)[i];
    if ((arg == "--flagfile" || arg == "-flagfile") && i + 1 < *argc) {
      arg += std::string("=") + (*argv)[++i];
    }
    const char* path = FlagfilePath(arg);
    if (path == nullptr) {
      expanded.push_back(arg);
      continue;
    }
    any = true;
    // gflags takes a comma-separated list of flagfiles.
    for (const std::string& file : SplitCommaList(path)) {
      std::vector<std::string> stack;
      std::string error;
      if (!ExpandFlagfile(file, tool, &stack, &expanded, &error)) {
        std::fprintf(stderr, "%s: error: %s\n", tool, error.c_str());
        std::exit(kExitBadFlags);
      }
    }
  }
  if (!any) return;
  pointers.clear();
  for (std::string& arg : expanded) pointers.push_back(arg.data());
  pointers.push_back(nullptr);
  *argc = static_cast<int>(expanded.size());
  *argv = pointers.data();
}

}  // namespace detail
}  // namespace orientrack
