#include "core/nd_array.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace orientrack {
namespace {

// Index errors are programmer errors (callers validate shapes against user data first), so they
// abort with the offending index rather than returning an error.
[[noreturn]] void IndexFailure(const NdArray& array, const std::vector<int64_t>& index,
                               const char* why) {
  std::string text = "(";
  for (size_t i = 0; i < index.size(); ++i) {
    if (i > 0) text += ", ";
    text += std::to_string(index[i]);
  }
  text += ")";
  std::fprintf(stderr, "NdArray: index %s into array of shape %s: %s\n", text.c_str(),
               array.ShapeString().c_str(), why);
  std::abort();
}

template <typename T>
double LoadAs(const uint8_t* element) {
  T value;
  std::memcpy(&value, element, sizeof(T));
  return static_cast<double>(value);
}

}  // namespace

const char* DTypeName(DType dtype) {
  switch (dtype) {
    case DType::kUint8:
      return "u1";
    case DType::kUint16:
      return "u2";
    case DType::kInt16:
      return "i2";
    case DType::kInt32:
      return "i4";
    case DType::kInt64:
      return "i8";
    case DType::kFloat32:
      return "f4";
    case DType::kFloat64:
      return "f8";
  }
  return "?";
}

int DTypeSize(DType dtype) {
  switch (dtype) {
    case DType::kUint8:
      return 1;
    case DType::kUint16:
      return 2;
    case DType::kInt16:
      return 2;
    case DType::kInt32:
      return 4;
    case DType::kInt64:
      return 8;
    case DType::kFloat32:
      return 4;
    case DType::kFloat64:
      return 8;
  }
  return 0;
}

int64_t NdArray::NumElements() const {
  int64_t count = 1;
  for (int64_t extent : shape) count *= extent;
  return count;
}

int64_t NdArray::Offset(const std::vector<int64_t>& index) const {
  if (index.size() != shape.size()) IndexFailure(*this, index, "wrong number of indices");
  for (size_t d = 0; d < index.size(); ++d) {
    if (index[d] < 0 || index[d] >= shape[d]) IndexFailure(*this, index, "out of range");
  }
  int64_t offset = 0;
  if (fortran_order) {
    // First index varies fastest.
    for (size_t d = index.size(); d-- > 0;) offset = offset * shape[d] + index[d];
  } else {
    for (size_t d = 0; d < index.size(); ++d) offset = offset * shape[d] + index[d];
  }
  return offset;
}

double NdArray::At(const std::vector<int64_t>& index) const {
  const int64_t offset = Offset(index);
  const int size = DTypeSize(dtype);
  if (static_cast<uint64_t>(offset + 1) * static_cast<uint64_t>(size) > bytes.size()) {
    IndexFailure(*this, index, "array holds fewer bytes than its shape needs");
  }
  const uint8_t* element = bytes.data() + offset * size;
  switch (dtype) {
    case DType::kUint8:
      return LoadAs<uint8_t>(element);
    case DType::kUint16:
      return LoadAs<uint16_t>(element);
    case DType::kInt16:
      return LoadAs<int16_t>(element);
    case DType::kInt32:
      return LoadAs<int32_t>(element);
    case DType::kInt64:
      return LoadAs<int64_t>(element);
    case DType::kFloat32:
      return LoadAs<float>(element);
    case DType::kFloat64:
      return LoadAs<double>(element);
  }
  return 0.0;
}

double NdArray::At2(int64_t i, int64_t j) const { return At({i, j}); }

std::string NdArray::ShapeString() const {
  std::string text = "(";
  for (size_t d = 0; d < shape.size(); ++d) {
    if (d > 0) text += ", ";
    text += std::to_string(shape[d]);
  }
  if (shape.size() == 1) text += ",";  // numpy writes a 1-tuple as (5,)
  text += ")";
  return text;
}

}  // namespace orientrack
