#include "tools/output_paths.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace orientrack {
namespace {

using ::testing::HasSubstr;

class OutputPathsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char pattern[] = "/tmp/output_paths_test.XXXXXX";
    ASSERT_NE(mkdtemp(pattern), nullptr);
    dir_ = pattern;
  }
  void TearDown() override {
    chmod((dir_ + "/locked").c_str(), 0755);
    std::system(("rm -rf '" + dir_ + "'").c_str());
  }
  std::string dir_;
};

TEST_F(OutputPathsTest, AcceptsFileInExistingFolder) {
  EXPECT_EQ(OutputFileProblem(dir_ + "/traj.csv"), "");
}

TEST_F(OutputPathsTest, RejectsFolderAsFile) {
  EXPECT_THAT(OutputFileProblem(dir_), HasSubstr("is a folder"));
  EXPECT_THAT(OutputFileProblem(dir_ + "/new/"), HasSubstr("is a folder"));
}

TEST_F(OutputPathsTest, RejectsFileInMissingFolderNamingIt) {
  EXPECT_EQ(OutputFileProblem(dir_ + "/no_such_dir/traj.csv"),
            "folder '" + dir_ + "/no_such_dir' does not exist");
}

TEST_F(OutputPathsTest, RejectsFileUnderAFile) {
  const std::string file = dir_ + "/plain";
  std::FILE* f = std::fopen(file.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fclose(f);
  EXPECT_THAT(OutputFileProblem(file + "/traj.csv"), HasSubstr("is not a folder"));
  EXPECT_THAT(OutputFolderProblem(file, true), HasSubstr("not a folder"));
}

TEST_F(OutputPathsTest, RejectsUnwritableFolder) {
  if (geteuid() == 0) GTEST_SKIP() << "root may write anywhere";
  const std::string locked = dir_ + "/locked";
  ASSERT_EQ(mkdir(locked.c_str(), 0555), 0);
  EXPECT_THAT(OutputFileProblem(locked + "/traj.csv"), HasSubstr("is not writable"));
  EXPECT_THAT(OutputFolderProblem(locked, false), HasSubstr("is not writable"));
}

TEST_F(OutputPathsTest, FolderMayBeCreatedUnderExistingOne) {
  EXPECT_EQ(OutputFolderProblem(dir_, false), "");
  EXPECT_EQ(OutputFolderProblem(dir_ + "/plots", false), "");
  EXPECT_THAT(OutputFolderProblem(dir_ + "/a/b/plots", false), HasSubstr("does not exist"));
  EXPECT_EQ(OutputFolderProblem(dir_ + "/a/b/plots", true), "");
}

TEST(HasExtension, IgnoresCase) {
  EXPECT_TRUE(HasExtension("pano.png", ".png"));
  EXPECT_TRUE(HasExtension("PANO.PNG", ".png"));
  EXPECT_FALSE(HasExtension("pano.jpg", ".png"));
  EXPECT_FALSE(HasExtension("png", ".png"));
}

}  // namespace
}  // namespace orientrack
