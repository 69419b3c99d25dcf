#include "io/mat_file.h"

#include <matio.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

namespace orientrack {
namespace {

// libmatio reports problems through a log function; its default one prints to stderr and calls
// abort() for errors. Library code must do neither, so the messages are captured instead and the
// most recent one is appended to our own error text. Warnings count too: a truncated file is only
// a warning to libmatio ("InflateData: Read beyond EOF error"), which then returns the variable
// zero-filled; valid files (all of ../shared/data) raise none.
thread_local std::string matio_last_message;

void CaptureMatioMessage(int log_level, char* message) {
  constexpr int kCaptured =
      MATIO_LOG_LEVEL_ERROR | MATIO_LOG_LEVEL_CRITICAL | MATIO_LOG_LEVEL_WARNING;
  if ((log_level & kCaptured) != 0 && message != nullptr) {
    matio_last_message = message;
  }
}

void InstallMatioLogger() {
  static std::once_flag once;
  std::call_once(once, [] { Mat_LogInitFunc("orientrack", &CaptureMatioMessage); });
}

std::string MatioDetail() {
  if (matio_last_message.empty()) return "";
  return " (libmatio: " + matio_last_message + ")";
}

// Closes the file and frees variables on every return path.
struct MatCloser {
  mat_t* mat = nullptr;
  ~MatCloser() {
    if (mat != nullptr) Mat_Close(mat);
  }
};
struct VarFreer {
  matvar_t* var = nullptr;
  ~VarFreer() {
    if (var != nullptr) Mat_VarFree(var);
  }
};

// The MATLAB v5 header: 116 bytes of text, 8 bytes subsystem offset, version 0x0100, endian
// "IM"/"MI".
bool CheckV5Header(const std::string& path, std::string* error) {
  FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) {
    *error = path + ": cannot open: " + std::strerror(errno);
    return false;
  }
  unsigned char header[128];
  const size_t got = std::fread(header, 1, sizeof(header), file);
  std::fclose(file);
  if (got < sizeof(header) || std::memcmp(header, "MATLAB ", 7) != 0) {
    *error = path + ": not a MATLAB v5 MAT-file (no 128-byte \"MATLAB 5.0 MAT-file\" header)";
    return false;
  }
  const bool little = header[126] == 'I' && header[127] == 'M';
  const bool big = header[126] == 'M' && header[127] == 'I';
  if (!little && !big) {
    *error = path + ": not a MATLAB v5 MAT-file (bad endian indicator at byte 126)";
    return false;
  }
  const int version =
      little ? (header[124] | (header[125] << 8)) : ((header[124] << 8) | header[125]);
  if (version == 0x0200) {
    *error =
        path + ": MATLAB v7.3 (HDF5) MAT-files are not supported; re-save with save(..., '-v7')";
    return false;
  }
  if (version != 0x0100) {
    char buffer[64];
    std::snprintf(buffer, sizeof(buffer), "0x%04x", version);
    *error = path + ": not a MATLAB v5 MAT-file (version " + buffer + " at byte 124)";
    return false;
  }
  return true;
}

const char* ClassName(matio_classes class_type) {
  switch (class_type) {
    case MAT_C_EMPTY:
      return "empty";
    case MAT_C_CELL:
      return "cell";
    case MAT_C_STRUCT:
      return "struct";
    case MAT_C_OBJECT:
      return "object";
    case MAT_C_CHAR:
      return "char";
    case MAT_C_SPARSE:
      return "sparse";
    case MAT_C_DOUBLE:
      return "double";
    case MAT_C_SINGLE:
      return "single";
    case MAT_C_INT8:
      return "int8";
    case MAT_C_UINT8:
      return "uint8";
    case MAT_C_INT16:
      return "int16";
    case MAT_C_UINT16:
      return "uint16";
    case MAT_C_INT32:
      return "int32";
    case MAT_C_UINT32:
      return "uint32";
    case MAT_C_INT64:
      return "int64";
    case MAT_C_UINT64:
      return "uint64";
    case MAT_C_FUNCTION:
      return "function";
    case MAT_C_OPAQUE:
      return "opaque";
  }
  return "unknown";
}

bool IsNumericClass(matio_classes class_type) {
  return class_type >= MAT_C_DOUBLE && class_type <= MAT_C_UINT64;
}

template <typename From, typename To>
void Widen(const void* data, int64_t count, std::vector<uint8_t>* bytes) {
  bytes->resize(static_cast<size_t>(count) * sizeof(To));
  const From* in = static_cast<const From*>(data);
  for (int64_t i = 0; i < count; ++i) {
    const To value = static_cast<To>(in[i]);
    std::memcpy(bytes->data() + i * sizeof(To), &value, sizeof(To));
  }
}

// Copies matio's column-major buffer (already in the class's C type, host byte order) into an
// NdArray. int8 / uint32 / uint64 have no DType of their own and are widened.
bool ToNdArray(const std::string& where, const matvar_t& var, int64_t count, NdArray* array,
               std::string* error) {
  const size_t raw_bytes = static_cast<size_t>(count) * Mat_SizeOfClass(var.class_type);
  if (count > 0 && (var.data == nullptr || var.nbytes < raw_bytes)) {
    *error = where + ": data is truncated (" + std::to_string(var.nbytes) + " bytes for " +
             std::to_string(count) + " " + ClassName(var.class_type) + " elements)";
    return false;
  }
  auto copy = [&](DType dtype) {
    array->dtype = dtype;
    array->bytes.resize(raw_bytes);
    if (raw_bytes > 0) std::memcpy(array->bytes.data(), var.data, raw_bytes);
  };
  switch (var.class_type) {
    case MAT_C_DOUBLE:
      copy(DType::kFloat64);
      break;
    case MAT_C_SINGLE:
      copy(DType::kFloat32);
      break;
    case MAT_C_UINT8:
      copy(DType::kUint8);
      break;
    case MAT_C_UINT16:
      copy(DType::kUint16);
      break;
    case MAT_C_INT16:
      copy(DType::kInt16);
      break;
    case MAT_C_INT32:
      copy(DType::kInt32);
      break;
    case MAT_C_INT64:
      copy(DType::kInt64);
      break;
    case MAT_C_INT8:
      array->dtype = DType::kInt16;
      Widen<int8_t, int16_t>(var.data, count, &array->bytes);
      break;
    case MAT_C_UINT32:
      array->dtype = DType::kInt64;
      Widen<uint32_t, int64_t>(var.data, count, &array->bytes);
      break;
    case MAT_C_UINT64: {
      const uint64_t* in = static_cast<const uint64_t*>(var.data);
      for (int64_t i = 0; i < count; ++i) {
        if (in[i] > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
          *error = where + ": uint64 element " + std::to_string(i) + " = " + std::to_string(in[i]) +
                   " does not fit in int64";
          return false;
        }
      }
      array->dtype = DType::kInt64;
      Widen<uint64_t, int64_t>(var.data, count, &array->bytes);
      break;
    }
    default:
      *error = where + ": class " + ClassName(var.class_type) + " is not numeric";
      return false;
  }
  return true;
}

}  // namespace

bool ReadMatFile(const std::string& path, ArrayDict* arrays, std::string* error) {
  arrays->clear();
  InstallMatioLogger();
  matio_last_message.clear();
  if (!CheckV5Header(path, error)) return false;

  struct stat info;
  if (stat(path.c_str(), &info) != 0) {
    *error = path + ": cannot stat: " + std::strerror(errno);
    return false;
  }
  // zlib cannot expand by more than ~1032:1, so a variable claiming more than this is corrupt
  // (and must not make matio try a huge allocation).
  const double max_bytes = 1100.0 * static_cast<double>(info.st_size) + 4096.0;

  MatCloser closer;
  closer.mat = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  if (closer.mat == nullptr) {
    *error = path + ": libmatio cannot open it as a MAT-file" + MatioDetail();
    return false;
  }
  if (Mat_GetVersion(closer.mat) != MAT_FT_MAT5) {
    *error = path + ": not a MATLAB v5 MAT-file";
    return false;
  }

  // First pass: names and headers only, so that sizes are checked before any data is read.
  std::vector<std::string> numeric_names;
  for (int index = 0;; ++index) {
    VarFreer header;
    header.var = Mat_VarReadNextInfo(closer.mat);
    if (header.var == nullptr) break;
    const matvar_t& var = *header.var;
    const std::string name = var.name != nullptr ? var.name : "";
    const std::string where = path + ": variable " + std::to_string(index) + " '" + name + "'";
    if (name.empty()) {
      *error = where + ": has no name";
      return false;
    }
    if (!IsNumericClass(var.class_type) || var.isComplex) continue;  // struct, cell, char, ...
    if (var.rank < 0 || var.rank > 32 || (var.rank > 0 && var.dims == nullptr)) {
      *error = where + ": bad rank " + std::to_string(var.rank);
      return false;
    }
    double elements = 1.0;
    for (int d = 0; d < var.rank; ++d) elements *= static_cast<double>(var.dims[d]);
    if (elements * static_cast<double>(Mat_SizeOfClass(var.class_type)) > max_bytes) {
      *error = where + ": claims " + std::to_string(elements) + " elements, more than a " +
               std::to_string(info.st_size) + "-byte file can hold";
      return false;
    }
    if (arrays->count(name) > 0 ||
        std::find(numeric_names.begin(), numeric_names.end(), name) != numeric_names.end()) {
      *error = where + ": appears twice";
      return false;
    }
    numeric_names.push_back(name);
  }
  if (!matio_last_message.empty()) {
    *error = path + ": corrupt MAT-file" + MatioDetail();
    return false;
  }

  // Second pass: the numeric variables' data.
  for (const std::string& name : numeric_names) {
    const std::string where = path + ": variable '" + name + "'";
    VarFreer full;
    full.var = Mat_VarRead(closer.mat, name.c_str());
    if (full.var == nullptr) {
      *error = where + ": cannot read its data" + MatioDetail();
      return false;
    }
    const matvar_t& var = *full.var;
    if (!IsNumericClass(var.class_type) || var.isComplex || var.rank < 0 || var.rank > 32 ||
        (var.rank > 0 && var.dims == nullptr)) {
      *error = where + ": changed between the header and the data pass (corrupt file)";
      return false;
    }
    NdArray array;
    array.fortran_order = true;
    int64_t count = 1;
    for (int d = 0; d < var.rank; ++d) {
      array.shape.push_back(static_cast<int64_t>(var.dims[d]));
      count *= static_cast<int64_t>(var.dims[d]);
    }
    if (static_cast<double>(count) * Mat_SizeOfClass(var.class_type) > max_bytes) {
      *error = where + ": too large for the file (corrupt)";
      return false;
    }
    if (!ToNdArray(where, var, count, &array, error)) return false;
    (*arrays)[name] = std::move(array);
  }
  if (!matio_last_message.empty()) {
    *error = path + ": corrupt MAT-file" + MatioDetail();
    arrays->clear();
    return false;
  }
  return true;
}

}  // namespace orientrack
