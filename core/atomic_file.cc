#include "core/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace orientrack {

AtomicFileWriter::AtomicFileWriter(std::string path) : path_(std::move(path)) {}

AtomicFileWriter::~AtomicFileWriter() {
  if (committed_ || temp_path_.empty()) return;
  if (stream_.is_open()) stream_.close();
  std::remove(temp_path_.c_str());
}

bool AtomicFileWriter::Open(std::string* error) {
  if (path_.empty()) {
    *error = "output path is empty";
    return false;
  }
  if (stream_.is_open() || committed_) {
    *error = path_ + ": AtomicFileWriter::Open called twice";
    return false;
  }
  std::error_code ec;
  path_ = ResolveOutputPath(path_);  // a link's target is replaced, the link stays
  const std::filesystem::file_status status = std::filesystem::status(path_, ec);
  if (std::filesystem::is_directory(status)) {
    *error = path_ + ": is a folder, not a file";
    return false;
  }
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    // A device or a FIFO: written in place (renaming a file onto it would replace it).
    direct_ = true;
    errno = 0;
    stream_.open(path_, std::ios::out | std::ios::binary);
    if (!stream_.is_open()) {
      const int saved = errno;
      *error = path_ + ": cannot open for writing: " +
               (saved != 0 ? std::strerror(saved) : "open failed");
      return false;
    }
    return true;
  }
  // Same folder as the target, so that rename() stays on one file system and is atomic.
  temp_path_ = path_ + ".tmp." + std::to_string(static_cast<long>(getpid()));
  errno = 0;
  stream_.open(temp_path_, std::ios::out | std::ios::binary | std::ios::trunc);
  if (!stream_.is_open()) {
    const int saved = errno;
    *error = path_ + ": cannot create temporary file " + temp_path_ + ": " +
             (saved != 0 ? std::strerror(saved) : "open failed");
    temp_path_.clear();  // nothing to remove
    return false;
  }
  return true;
}

bool AtomicFileWriter::Commit(std::string* error) {
  if (committed_) return true;
  if (!stream_.is_open()) {
    *error = path_ + ": not open (AtomicFileWriter::Open failed or was not called)";
    return false;
  }
  errno = 0;
  stream_.flush();
  const bool write_ok = static_cast<bool>(stream_);
  int saved = errno;
  stream_.close();
  if (direct_) {
    if (!write_ok || stream_.fail()) {
      if (saved == 0) saved = errno;
      *error = path_ + ": write failed: " + (saved != 0 ? std::strerror(saved) : "stream error");
      return false;
    }
    committed_ = true;
    return true;
  }
  if (!write_ok || stream_.fail()) {
    if (saved == 0) saved = errno;
    *error = path_ + ": write to " + temp_path_ +
             " failed: " + (saved != 0 ? std::strerror(saved) : "stream error");
    std::remove(temp_path_.c_str());
    temp_path_.clear();
    return false;
  }
  if (std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    saved = errno;
    *error = path_ + ": cannot rename " + temp_path_ + " onto it: " + std::strerror(saved);
    std::remove(temp_path_.c_str());
    temp_path_.clear();
    return false;
  }
  committed_ = true;
  return true;
}

std::string ResolveOutputPath(const std::string& path) {
  std::filesystem::path resolved = path;
  std::error_code ec;
  for (int links = 0; links < 40; ++links) {
    if (!std::filesystem::is_symlink(std::filesystem::symlink_status(resolved, ec))) break;
    const std::filesystem::path target = std::filesystem::read_symlink(resolved, ec);
    if (ec) break;
    resolved = target.is_absolute() ? target : resolved.parent_path() / target;
  }
  return resolved.string();
}

bool IsSpecialFile(const std::string& path) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  return !ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status) &&
         !std::filesystem::is_directory(status);
}

bool WriteFileAtomically(const std::string& path, const std::string& contents, std::string* error) {
  AtomicFileWriter writer(path);
  if (!writer.Open(error)) return false;
  writer.stream().write(contents.data(), static_cast<std::streamsize>(contents.size()));
  return writer.Commit(error);
}

}  // namespace orientrack
