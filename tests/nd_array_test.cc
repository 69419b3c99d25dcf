#include "core/nd_array.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <vector>

namespace orientrack {
namespace {

template <typename T>
NdArray ArrayOf(DType dtype, std::vector<int64_t> shape, const std::vector<T>& memory,
                bool fortran_order) {
  NdArray array;
  array.dtype = dtype;
  array.shape = std::move(shape);
  array.fortran_order = fortran_order;
  array.bytes.resize(memory.size() * sizeof(T));
  std::memcpy(array.bytes.data(), memory.data(), array.bytes.size());
  return array;
}

TEST(NdArray, DTypeNamesAndSizesMatchNumpy) {
  EXPECT_STREQ(DTypeName(DType::kUint8), "u1");
  EXPECT_STREQ(DTypeName(DType::kUint16), "u2");
  EXPECT_STREQ(DTypeName(DType::kInt16), "i2");
  EXPECT_STREQ(DTypeName(DType::kInt32), "i4");
  EXPECT_STREQ(DTypeName(DType::kInt64), "i8");
  EXPECT_STREQ(DTypeName(DType::kFloat32), "f4");
  EXPECT_STREQ(DTypeName(DType::kFloat64), "f8");
  EXPECT_EQ(DTypeSize(DType::kUint8), 1);
  EXPECT_EQ(DTypeSize(DType::kUint16), 2);
  EXPECT_EQ(DTypeSize(DType::kInt16), 2);
  EXPECT_EQ(DTypeSize(DType::kInt32), 4);
  EXPECT_EQ(DTypeSize(DType::kInt64), 8);
  EXPECT_EQ(DTypeSize(DType::kFloat32), 4);
  EXPECT_EQ(DTypeSize(DType::kFloat64), 8);
}

TEST(NdArray, NumElementsIsProductOfShapeAndOneForRankZero) {
  NdArray array;
  EXPECT_EQ(array.NumElements(), 1);
  EXPECT_EQ(array.Rank(), 0);
  array.shape = {6, 5645};
  EXPECT_EQ(array.NumElements(), 33870);
  array.shape = {240, 320, 3, 7};
  EXPECT_EQ(array.NumElements(), 240 * 320 * 3 * 7);
  array.shape = {3, 0, 2};
  EXPECT_EQ(array.NumElements(), 0);
}

TEST(NdArray, OffsetHonoursMemoryOrder) {
  NdArray c_order;
  c_order.shape = {2, 3, 4};
  EXPECT_EQ(c_order.Offset({0, 0, 0}), 0);
  EXPECT_EQ(c_order.Offset({0, 0, 1}), 1);
  EXPECT_EQ(c_order.Offset({0, 1, 0}), 4);
  EXPECT_EQ(c_order.Offset({1, 2, 3}), 23);
  NdArray fortran = c_order;
  fortran.fortran_order = true;
  EXPECT_EQ(fortran.Offset({1, 0, 0}), 1);
  EXPECT_EQ(fortran.Offset({0, 1, 0}), 2);
  EXPECT_EQ(fortran.Offset({0, 0, 1}), 6);
  EXPECT_EQ(fortran.Offset({1, 2, 3}), 23);
  EXPECT_EQ(fortran.Offset({1, 1, 1}), 1 + 2 + 6);
}

TEST(NdArray, AtReadsEveryDTypeAsDouble) {
  // (2, 3) Fortran: memory holds columns, so element (i, j) is memory[j * 2 + i].
  const NdArray u16 = ArrayOf<uint16_t>(DType::kUint16, {2, 3}, {1, 2, 3, 4, 65535, 6}, true);
  EXPECT_EQ(u16.At2(0, 0), 1.0);
  EXPECT_EQ(u16.At2(1, 0), 2.0);
  EXPECT_EQ(u16.At2(0, 1), 3.0);
  EXPECT_EQ(u16.At2(0, 2), 65535.0);
  EXPECT_EQ(u16.At2(1, 2), 6.0);
  const NdArray c16 = ArrayOf<uint16_t>(DType::kUint16, {2, 3}, {1, 2, 3, 4, 5, 6}, false);
  EXPECT_EQ(c16.At2(0, 1), 2.0);
  EXPECT_EQ(c16.At2(1, 0), 4.0);

  EXPECT_EQ(ArrayOf<uint8_t>(DType::kUint8, {2}, {7, 255}, false).At({1}), 255.0);
  EXPECT_EQ(ArrayOf<int16_t>(DType::kInt16, {1}, {-32768}, false).At({0}), -32768.0);
  EXPECT_EQ(ArrayOf<int32_t>(DType::kInt32, {1}, {-2000000000}, false).At({0}), -2e9);
  EXPECT_EQ(ArrayOf<int64_t>(DType::kInt64, {1}, {-(int64_t{1} << 40)}, false).At({0}),
            -1099511627776.0);
  EXPECT_EQ(ArrayOf<float>(DType::kFloat32, {1}, {0.375f}, false).At({0}), 0.375);
  const NdArray f8 = ArrayOf<double>(DType::kFloat64, {}, {1296636783.735697}, false);
  EXPECT_EQ(f8.At({}), 1296636783.735697);
  const NdArray rank4 =
      ArrayOf<uint8_t>(DType::kUint8, {2, 2, 1, 2}, {0, 1, 2, 3, 4, 5, 6, 7}, true);
  EXPECT_EQ(rank4.At({1, 0, 0, 1}), 5.0);
  EXPECT_EQ(rank4.At({0, 1, 0, 1}), 6.0);
}

TEST(NdArray, ShapeStringMatchesNumpy) {
  NdArray array;
  EXPECT_EQ(array.ShapeString(), "()");
  array.shape = {5};
  EXPECT_EQ(array.ShapeString(), "(5,)");
  array.shape = {6, 5645};
  EXPECT_EQ(array.ShapeString(), "(6, 5645)");
  array.shape = {240, 320, 3, 9};
  EXPECT_EQ(array.ShapeString(), "(240, 320, 3, 9)");
}

TEST(NdArrayDeathTest, OutOfRangeIndexIsAProgrammerError) {
  const NdArray array = ArrayOf<double>(DType::kFloat64, {2, 3}, {1, 2, 3, 4, 5, 6}, false);
  EXPECT_DEATH((void)array.At2(2, 0), "index \\(2, 0\\) into array of shape \\(2, 3\\)");
  EXPECT_DEATH((void)array.At({0}), "wrong number of indices");
  EXPECT_DEATH((void)array.At2(0, -1), "out of range");
}

}  // namespace
}  // namespace orientrack
