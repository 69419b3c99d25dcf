#include "core/image_file.h"

#include <algorithm>
#include <array>
#include <fstream>
#include <vector>

namespace orientrack {
namespace {

// How far from the end the end marker may lie (some writers pad after it).
constexpr std::streamoff kTailBytes = 64;

bool Contains(const std::vector<unsigned char>& bytes, const std::vector<unsigned char>& what) {
  return std::search(bytes.begin(), bytes.end(), what.begin(), what.end()) != bytes.end();
}

}  // namespace

bool CheckImageFileIsWhole(const std::string& path, std::string* error) {
  std::ifstream file(path, std::ios::binary);
  if (!file) return true;
  std::array<unsigned char, 8> head{};
  file.read(reinterpret_cast<char*>(head.data()), head.size());
  const std::streamsize head_size = file.gcount();
  const bool jpeg = head_size >= 3 && head[0] == 0xFF && head[1] == 0xD8 && head[2] == 0xFF;
  const std::array<unsigned char, 8> png_signature = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  const bool png = head_size == 8 && head == png_signature;
  if (!jpeg && !png) return true;
  file.clear();
  file.seekg(0, std::ios::end);
  const std::streamoff size = file.tellg();
  const std::streamoff from = std::max<std::streamoff>(0, size - kTailBytes);
  file.seekg(from);
  std::vector<unsigned char> tail(static_cast<size_t>(size - from));
  file.read(reinterpret_cast<char*>(tail.data()), static_cast<std::streamsize>(tail.size()));
  tail.resize(static_cast<size_t>(std::max<std::streamsize>(0, file.gcount())));
  if (jpeg && !Contains(tail, {0xFF, 0xD9})) {
    *error = path + ": truncated JPEG (no end-of-image marker in its last 64 bytes)";
    return false;
  }
  if (png && !Contains(tail, {'I', 'E', 'N', 'D'})) {
    *error = path + ": truncated PNG (no IEND chunk in its last 64 bytes)";
    return false;
  }
  return true;
}

}  // namespace orientrack
