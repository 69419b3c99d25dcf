// Never leave a half-written output: write to a temporary file in the same folder, then rename.
// A symbolic link is followed (its target replaced, the link kept); a path that is not a regular
// file (a device such as /dev/null, a FIFO) is written directly, never replaced by a file; a
// folder is refused.
#ifndef ORIENTRACK_CORE_ATOMIC_FILE_H_
#define ORIENTRACK_CORE_ATOMIC_FILE_H_

#include <fstream>
#include <string>

namespace orientrack {

class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(std::string path);
  ~AtomicFileWriter();  // removes the temporary file unless Commit() succeeded
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  [[nodiscard]] bool Open(std::string* error);  // creates "<path>.tmp.<pid>"
  std::ofstream& stream() { return stream_; }
  // Flushes, closes and renames onto the final path. False (with *error) on any write failure.
  [[nodiscard]] bool Commit(std::string* error);

 private:
  std::string path_;
  std::string temp_path_;
  std::ofstream stream_;
  bool committed_ = false;
  bool direct_ = false;  // path_ is not a regular file: written in place, no rename
};

[[nodiscard]] bool WriteFileAtomically(const std::string& path, const std::string& contents,
                                       std::string* error);

// Where an output written to `path` lands: `path` with its symbolic links followed (a link's
// target relative to the link's folder, a chain of at most 40), the last one's target even when
// it does not exist yet. `path` itself when it is no link.
std::string ResolveOutputPath(const std::string& path);

// Whether `path` exists and is neither a regular file nor a folder (a device such as /dev/null,
// a FIFO): an output there is written in place.
bool IsSpecialFile(const std::string& path);

}  // namespace orientrack

#endif  // ORIENTRACK_CORE_ATOMIC_FILE_H_
