// Whether an image file is whole: a JPEG or PNG cut short is decoded by OpenCV without an error
// (JPEG: the missing part grey, libjpeg's warning on stderr) or with libpng's own line on stderr.
// Checked from the file's bytes before it is decoded.
#ifndef ORIENTRACK_CORE_IMAGE_FILE_H_
#define ORIENTRACK_CORE_IMAGE_FILE_H_

#include <string>

namespace orientrack {

// False with "<path>: truncated JPEG/PNG (...)" when a JPEG (FF D8 FF) has no end-of-image marker
// (FF D9) or a PNG no IEND chunk in its last 64 bytes. Other formats, and files that cannot be
// opened (the decoder names those), pass.
[[nodiscard]] bool CheckImageFileIsWhole(const std::string& path, std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_CORE_IMAGE_FILE_H_
