// Where tests find the shared real recordings and the built tools.
#ifndef ORIENTRACK_TESTS_TEST_DATA_H_
#define ORIENTRACK_TESTS_TEST_DATA_H_

#include <sys/stat.h>

#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace orientrack::testing {

inline std::string SharedDataPath(const std::string& relative) {
  return std::string(ORIENTRACK_SHARED_DATA_DIR) + "/" + relative;
}
inline bool SharedDataAvailable() {
  struct stat info;
  return stat(ORIENTRACK_SHARED_DATA_DIR, &info) == 0 && S_ISDIR(info.st_mode);
}
inline std::string ToolPath(const std::string& tool) {
  return std::string(ORIENTRACK_BIN_DIR) + "/" + tool;
}
// A file `name` in GoogleTest's temporary folder, and writing raw bytes to one.
inline std::string TempPath(const std::string& name) { return ::testing::TempDir() + "/" + name; }
inline void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

}  // namespace orientrack::testing

// Real-data tests need ../shared/data beside the checkout (as CI has it).
#define ORIENTRACK_REQUIRE_SHARED_DATA()                                         \
  do {                                                                            \
    if (!::orientrack::testing::SharedDataAvailable())                            \
      GTEST_SKIP() << "shared data not found at " ORIENTRACK_SHARED_DATA_DIR;     \
  } while (0)

#endif  // ORIENTRACK_TESTS_TEST_DATA_H_
