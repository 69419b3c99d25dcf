// Where tests find the shared real recordings and the built tools.
#ifndef ORIENTRACK_TESTS_TEST_DATA_H_
#define ORIENTRACK_TESTS_TEST_DATA_H_

#include <string>
#include <sys/stat.h>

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

}  // namespace orientrack::testing

// Real-data tests need ../shared/data beside the checkout (as CI has it).
#define ORIENTRACK_REQUIRE_SHARED_DATA()                                         \
  do {                                                                            \
    if (!::orientrack::testing::SharedDataAvailable())                            \
      GTEST_SKIP() << "shared data not found at " ORIENTRACK_SHARED_DATA_DIR;     \
  } while (0)

#endif  // ORIENTRACK_TESTS_TEST_DATA_H_
