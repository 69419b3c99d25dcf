// Outputs checked before the work: a tool that would fail to write its result after minutes of
// solving or stitching says so at once, naming the flag, and exits kExitBadFlags.
#ifndef ORIENTRACK_TOOLS_OUTPUT_PATHS_H_
#define ORIENTRACK_TOOLS_OUTPUT_PATHS_H_

#include <string>
#include <vector>

namespace orientrack {

// Why `path` cannot receive an output file written atomically (a temporary file beside it, then
// renamed): empty, ends in '/', is a folder, or its folder is missing, not a folder or not
// writable. "" when it can.
std::string OutputFileProblem(const std::string& path);

// Why `path` cannot be used as an output folder: it exists and is not a writable folder, or it is
// missing and cannot be created (with create_parents, missing folders above it are created too:
// the nearest one that exists must be writable; else its parent must exist and be writable).
// "" when it can.
std::string OutputFolderProblem(const std::string& path, bool create_parents);

// FailFlag(tool, flag, path, OutputFileProblem(path)) when there is a problem, else 0. An empty
// path (an optional output not asked for) passes.
[[nodiscard]] int CheckOutputFileFlag(const char* tool, const char* flag, const std::string& path);
// The same for a folder (OutputFolderProblem).
[[nodiscard]] int CheckOutputFolderFlag(const char* tool, const char* flag, const std::string& path,
                                        bool create_parents);

// A flag naming a file (without the dashes) and its value.
struct FileFlag {
  const char* flag;
  std::string path;
};

// Refuses (FailFlag, kExitBadFlags) an output that is the same file as an input (it would be
// overwritten with the result: compared as files, through links) or as another output (the same
// path). Empty and "-" (standard input or output) paths pass. 0 when all are distinct.
[[nodiscard]] int CheckOutputsAreNotInputs(const char* tool, const std::vector<FileFlag>& inputs,
                                           const std::vector<FileFlag>& outputs);

// True when `path` ends in `extension` (".png"), ignoring case.
bool HasExtension(const std::string& path, const std::string& extension);

}  // namespace orientrack

#endif  // ORIENTRACK_TOOLS_OUTPUT_PATHS_H_
