#include "tools/output_paths.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "core/atomic_file.h"
#include "tools/cli.h"

namespace orientrack {
namespace {

bool IsFolder(const std::string& path) {
  struct stat info;
  return stat(path.c_str(), &info) == 0 && S_ISDIR(info.st_mode);
}

bool Exists(const std::string& path) {
  struct stat info;
  return stat(path.c_str(), &info) == 0;
}

// "a/b/c" -> "a/b", "c" -> ".", "/c" -> "/"; trailing slashes of `path` ignored.
std::string Parent(std::string path) {
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

// Why files cannot be created in `folder`, "" if they can.
std::string FolderWritableProblem(const std::string& folder) {
  if (!Exists(folder)) return "folder '" + folder + "' does not exist";
  if (!IsFolder(folder)) return "'" + folder + "' is not a folder";
  if (access(folder.c_str(), W_OK | X_OK) != 0) {
    return "folder '" + folder + "' is not writable (" + std::strerror(errno) + ")";
  }
  return "";
}

}  // namespace

std::string OutputFileProblem(const std::string& path) {
  if (path.empty()) return "is empty (expected a file path)";
  if (path.back() == '/' || IsFolder(path)) return "is a folder (expected a file path)";
  if (IsSpecialFile(path)) {  // a device or FIFO, written in place
    return access(path.c_str(), W_OK) == 0
               ? ""
               : std::string("is not writable (") + std::strerror(errno) + ")";
  }
  // The temporary file goes beside where the output lands: a link's target.
  return FolderWritableProblem(Parent(ResolveOutputPath(path)));
}

std::string OutputFolderProblem(const std::string& path, bool create_parents) {
  if (path.empty()) return "is empty (expected a folder)";
  if (Exists(path)) {
    if (!IsFolder(path)) return "exists and is not a folder";
    if (access(path.c_str(), W_OK | X_OK) != 0) {
      return std::string("folder is not writable (") + std::strerror(errno) + ")";
    }
    return "";
  }
  std::string parent = Parent(path);
  if (create_parents) {
    while (!Exists(parent) && parent != "/" && parent != ".") parent = Parent(parent);
  }
  return FolderWritableProblem(parent);
}

int CheckOutputFileFlag(const char* tool, const char* flag, const std::string& path) {
  if (path.empty()) return 0;
  const std::string problem = OutputFileProblem(path);
  return problem.empty() ? 0 : FailFlag(tool, flag, path, problem);
}

int CheckOutputFolderFlag(const char* tool, const char* flag, const std::string& path,
                          bool create_parents) {
  if (path.empty()) return 0;
  const std::string problem = OutputFolderProblem(path, create_parents);
  return problem.empty() ? 0 : FailFlag(tool, flag, path, problem);
}

bool HasExtension(const std::string& path, const std::string& extension) {
  if (path.size() < extension.size()) return false;
  for (size_t i = 0; i < extension.size(); ++i) {
    const char a = path[path.size() - extension.size() + i];
    if (std::tolower(static_cast<unsigned char>(a)) !=
        std::tolower(static_cast<unsigned char>(extension[i]))) {
      return false;
    }
  }
  return true;
}

int CheckOutputsAreNotInputs(const char* tool, const std::vector<FileFlag>& inputs,
                             const std::vector<FileFlag>& outputs) {
  // Standard input or output, and devices such as /dev/null, written in place, are never
  // overwritten files.
  auto given = [](const std::string& path) {
    return !path.empty() && path != "-" && !IsSpecialFile(path);
  };
  auto same_file = [](const std::string& a, const std::string& b) {
    std::error_code ec;
    if (std::filesystem::equivalent(a, b, ec) && !ec) return true;
    const std::filesystem::path ca = std::filesystem::weakly_canonical(a, ec);
    if (ec) return false;
    const std::filesystem::path cb = std::filesystem::weakly_canonical(b, ec);
    return !ec && ca == cb;
  };
  for (size_t o = 0; o < outputs.size(); ++o) {
    const FileFlag& out = outputs[o];
    if (!given(out.path)) continue;
    for (const FileFlag& in : inputs) {
      if (given(in.path) && same_file(out.path, in.path)) {
        return FailFlag(tool, out.flag, out.path,
                        std::string("is the input --") + in.flag +
                            ": it would be overwritten (write the result elsewhere)");
      }
    }
    for (size_t p = 0; p < o; ++p) {
      if (given(outputs[p].path) && same_file(out.path, outputs[p].path)) {
        return FailFlag(tool, out.flag, out.path,
                        std::string("is also --") + outputs[p].flag + " (two outputs, one file)");
      }
    }
  }
  return 0;
}

}  // namespace orientrack
