// SHA-256 (FIPS 180-4) of bytes and of files: a device calibration names the recordings it was
// fitted on by file name and content hash, not by the calibrating machine's paths.
#ifndef ORIENTRACK_CORE_SHA256_H_
#define ORIENTRACK_CORE_SHA256_H_

#include <string>

namespace orientrack {

// Lower-case hex, 64 characters.
std::string Sha256Hex(const std::string& bytes);
// Of a file's contents; false with *error naming the file when it cannot be read.
[[nodiscard]] bool Sha256OfFile(const std::string& path, std::string* hex, std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_CORE_SHA256_H_
