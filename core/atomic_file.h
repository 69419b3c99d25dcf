// Never leave a half-written output: write to a temporary file in the same folder, then rename.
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
};

[[nodiscard]] bool WriteFileAtomically(const std::string& path, const std::string& contents,
                                       std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_CORE_ATOMIC_FILE_H_
