#include "core/atomic_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <csignal>
#include <fstream>
#include <string>


namespace orientrack {
namespace {

using ::testing::HasSubstr;

bool Exists(const std::string& path) {
  struct stat info;
  return stat(path.c_str(), &info) == 0;
}

std::string Contents(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string TempOf(const std::string& path) {
  return path + ".tmp." + std::to_string(static_cast<long>(getpid()));
}

TEST(AtomicFileWriter, CommitRenamesTheTemporaryFile) {
  const std::string path = ::testing::TempDir() + "/atomic_commit.txt";
  std::remove(path.c_str());
  AtomicFileWriter writer(path);
  std::string error;
  ASSERT_TRUE(writer.Open(&error)) << error;
  writer.stream() << "hello\n";
  EXPECT_TRUE(Exists(TempOf(path)));
  EXPECT_FALSE(Exists(path)) << "nothing at the final path before Commit";
  ASSERT_TRUE(writer.Commit(&error)) << error;
  EXPECT_EQ(Contents(path), "hello\n");
  EXPECT_FALSE(Exists(TempOf(path)));
}

TEST(AtomicFileWriter, UncommittedWriterLeavesNoFile) {
  const std::string path = ::testing::TempDir() + "/atomic_abandoned.txt";
  std::remove(path.c_str());
  {
    AtomicFileWriter writer(path);
    std::string error;
    ASSERT_TRUE(writer.Open(&error)) << error;
    writer.stream() << "partial";
  }
  EXPECT_FALSE(Exists(path));
  EXPECT_FALSE(Exists(TempOf(path)));
}

TEST(AtomicFileWriter, UncommittedWriterKeepsThePreviousFile) {
  const std::string path = ::testing::TempDir() + "/atomic_previous.txt";
  std::string error;
  ASSERT_TRUE(WriteFileAtomically(path, "old", &error)) << error;
  {
    AtomicFileWriter writer(path);
    ASSERT_TRUE(writer.Open(&error)) << error;
    writer.stream() << "new but abandoned";
  }
  EXPECT_EQ(Contents(path), "old");
  ASSERT_TRUE(WriteFileAtomically(path, "replaced", &error)) << error;
  EXPECT_EQ(Contents(path), "replaced");
}

TEST(AtomicFileWriter, OpenInMissingFolderNamesPathAndReason) {
  const std::string path = ::testing::TempDir() + "/no_such_folder/out.txt";
  AtomicFileWriter writer(path);
  std::string error;
  EXPECT_FALSE(writer.Open(&error));
  EXPECT_THAT(error, HasSubstr(path));
  EXPECT_THAT(error, HasSubstr("No such file or directory"));
  EXPECT_FALSE(writer.Commit(&error));
  EXPECT_FALSE(Exists(path));
}

TEST(AtomicFileWriter, AFolderIsRefusedAndNoTemporaryFileMade) {
  const std::string path = ::testing::TempDir() + "/atomic_target_is_a_folder";
  mkdir(path.c_str(), 0755);
  std::string error;
  EXPECT_FALSE(WriteFileAtomically(path, "data", &error));
  EXPECT_EQ(error, path + ": is a folder, not a file");
  EXPECT_FALSE(Exists(TempOf(path)));
}

TEST(AtomicFileWriter, ALinkKeepsPointingAtTheReplacedTarget) {
  const std::string target = ::testing::TempDir() + "/atomic_link_target";
  const std::string link = ::testing::TempDir() + "/atomic_link";
  std::string error;
  ASSERT_TRUE(WriteFileAtomically(target, "old", &error)) << error;
  std::remove(link.c_str());
  ASSERT_EQ(symlink(target.c_str(), link.c_str()), 0);
  ASSERT_TRUE(WriteFileAtomically(link, "new", &error)) << error;
  struct stat info;
  ASSERT_EQ(lstat(link.c_str(), &info), 0);
  EXPECT_TRUE(S_ISLNK(info.st_mode));
  EXPECT_EQ(Contents(target), "new");
  EXPECT_FALSE(Exists(TempOf(target)));
  std::remove(link.c_str());
  std::remove(target.c_str());
}

TEST(AtomicFileWriter, ADeviceIsWrittenInPlaceNotReplaced) {
  std::string error;
  ASSERT_TRUE(WriteFileAtomically("/dev/null", "discarded", &error)) << error;
  struct stat info;
  ASSERT_EQ(stat("/dev/null", &info), 0);
  EXPECT_TRUE(S_ISCHR(info.st_mode));
  EXPECT_FALSE(Exists(TempOf("/dev/null")));
}

}  // namespace
}  // namespace orientrack
