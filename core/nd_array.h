// A typed n-dimensional array as numpy and MATLAB files hold it: the common currency of the
// pickle and MATLAB readers.
#ifndef ORIENTRACK_CORE_ND_ARRAY_H_
#define ORIENTRACK_CORE_ND_ARRAY_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace orientrack {

enum class DType { kUint8, kUint16, kInt16, kInt32, kInt64, kFloat32, kFloat64 };

// numpy's name for the type: "u1", "u2", "i2", "i4", "i8", "f4", "f8".
const char* DTypeName(DType dtype);
int DTypeSize(DType dtype);  // bytes per element

struct NdArray {
  DType dtype = DType::kFloat64;
  std::vector<int64_t> shape;   // numpy order: shape[0] is the first index
  bool fortran_order = false;   // memory layout of `bytes`
  std::vector<uint8_t> bytes;   // elements in native (little-endian host) byte order

  int64_t NumElements() const;  // product of shape (1 for rank 0)
  int Rank() const { return static_cast<int>(shape.size()); }
  // Element at a multi-index (one entry per dimension), converted to double. Honours
  // fortran_order. Indices are CHECKed: callers validate shapes first.
  double At(const std::vector<int64_t>& index) const;
  double At2(int64_t i, int64_t j) const;  // rank-2 shortcut
  // Flat memory offset (in elements) of a multi-index.
  int64_t Offset(const std::vector<int64_t>& index) const;
  // "(6, 5645)" — for error messages.
  std::string ShapeString() const;
};

// A file's top-level content: a dict of arrays, or one bare array stored under the key "".
using ArrayDict = std::map<std::string, NdArray>;

}  // namespace orientrack

#endif  // ORIENTRACK_CORE_ND_ARRAY_H_
