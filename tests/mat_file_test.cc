#include "io/mat_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "io/pickle.h"
#include "tests/test_data.h"

namespace orientrack {
namespace {

using ::orientrack::testing::SharedDataPath;
using ::orientrack::testing::TempPath;
using ::orientrack::testing::WriteBytes;
using ::testing::HasSubstr;


std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(MatFile, ReadsEse650ImuRawWithMatlabShape) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  ArrayDict arrays;
  std::string error;
  ASSERT_TRUE(ReadMatFile(SharedDataPath("ese650/imuRaw1.mat"), &arrays, &error)) << error;
  ASSERT_EQ(arrays.count("vals"), 1u);
  ASSERT_EQ(arrays.count("ts"), 1u);
  const NdArray& vals = arrays.at("vals");
  EXPECT_TRUE(vals.fortran_order);
  EXPECT_EQ(vals.shape, (std::vector<int64_t>{6, 5645}));
  EXPECT_EQ(arrays.at("ts").shape, (std::vector<int64_t>{1, 5645}));
  // First sample, rows [Ax, Ay, Az, Wz, Wx, Wy].
  const double first[6] = {511, 501, 605, 370, 374, 376};
  for (int row = 0; row < 6; ++row) EXPECT_EQ(vals.At2(row, 0), first[row]) << "row " << row;
  EXPECT_NEAR(arrays.at("ts").At2(0, 0), 1296636784.0, 1.0);
}

TEST(MatFile, Ese650ValuesEqualTheEce276aPickles) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  std::string error;
  for (const char* kind : {"imuRaw1", "viconRot1"}) {
    ArrayDict mat, pickle;
    ASSERT_TRUE(ReadMatFile(SharedDataPath(std::string("ese650/") + kind + ".mat"), &mat, &error))
        << error;
    ASSERT_TRUE(
        ReadPickleFile(SharedDataPath(std::string("ece276a/") + kind + ".p"), &pickle, &error))
        << error;
    for (const char* key : {"vals", "rots", "ts"}) {
      if (pickle.count(key) == 0) continue;
      ASSERT_EQ(mat.count(key), 1u) << kind << " " << key;
      const NdArray& a = mat.at(key);
      const NdArray& b = pickle.at(key);
      ASSERT_EQ(a.shape, b.shape) << kind << " " << key;
      std::vector<int64_t> index(a.shape.size(), 0);
      int64_t checked = 0;
      // Walk every multi-index (odometer order).
      while (true) {
        ASSERT_EQ(a.At(index), b.At(index)) << kind << " " << key << " at flat " << checked;
        ++checked;
        size_t d = 0;
        while (d < index.size() && ++index[d] == a.shape[d]) index[d++] = 0;
        if (d == index.size()) break;
      }
      EXPECT_EQ(checked, a.NumElements());
    }
  }
}

TEST(MatFile, ReadsViconRotations) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  ArrayDict arrays;
  std::string error;
  ASSERT_TRUE(ReadMatFile(SharedDataPath("ese650/viconRot1.mat"), &arrays, &error)) << error;
  const NdArray& rots = arrays.at("rots");
  EXPECT_EQ(rots.shape, (std::vector<int64_t>{3, 3, 5561}));
  EXPECT_NEAR(rots.At({0, 0, 0}), 0.9999263299, 1e-9);
  EXPECT_NEAR(rots.At({1, 0, 0}), 0.004557965814, 1e-11);
}

TEST(MatFile, ReadsBroadTrial) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  ArrayDict arrays;
  std::string error;
  ASSERT_TRUE(
      ReadMatFile(SharedDataPath("broad/02_undisturbed_slow_rotation_B.mat"), &arrays, &error))
      << error;
  for (const char* key :
       {"imu_gyr", "imu_acc", "imu_mag", "opt_quat", "opt_pos", "movement", "sampling_rate"}) {
    EXPECT_EQ(arrays.count(key), 1u) << key;
  }
  EXPECT_NEAR(arrays.at("sampling_rate").At2(0, 0), 285.714, 0.01);
  const NdArray& quat = arrays.at("opt_quat");
  ASSERT_EQ(quat.Rank(), 2);
  EXPECT_EQ(quat.shape[1], 4);
  EXPECT_EQ(arrays.at("imu_gyr").shape, (std::vector<int64_t>{quat.shape[0], 3}));
  EXPECT_TRUE(std::isnan(quat.At2(0, 0)));  // markers not visible at the start
  EXPECT_EQ(arrays.at("movement").dtype, DType::kUint8);
}

TEST(MatFile, RejectsFilesThatAreNotMat) {
  std::string error;
  ArrayDict arrays;
  const std::string text = TempPath("not_a_mat.mat");
  WriteBytes(text, "t,gx,gy,gz\n1,2,3,4\n");
  EXPECT_FALSE(ReadMatFile(text, &arrays, &error));
  EXPECT_THAT(error, HasSubstr(text + ": not a MATLAB v5 MAT-file"));

  EXPECT_FALSE(ReadMatFile(TempPath("missing.mat"), &arrays, &error));
  EXPECT_THAT(error, HasSubstr("No such file or directory"));

  std::string v73(128, ' ');
  v73.replace(0, 19, "MATLAB 7.3 MAT-file");
  v73[124] = 0x00;
  v73[125] = 0x02;
  v73[126] = 'I';
  v73[127] = 'M';
  const std::string hdf5 = TempPath("v73.mat");
  WriteBytes(hdf5, v73 + std::string(64, '\0'));
  EXPECT_FALSE(ReadMatFile(hdf5, &arrays, &error));
  EXPECT_THAT(error, HasSubstr("v7.3"));
}

TEST(MatFile, GarbageAfterAValidHeaderIsAnErrorNotACrash) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  const std::string real = ReadBytes(SharedDataPath("ese650/imuRaw1.mat"));
  ASSERT_GT(real.size(), 1000u);
  std::string error;
  ArrayDict arrays;

  // Header, then a variable tag claiming a huge uncompressed matrix.
  std::string huge = real.substr(0, 128);
  const unsigned char tag[] = {14, 0, 0, 0, 0xf0, 0xff, 0xff, 0x7f};  // miMATRIX, 2 GiB
  huge.append(reinterpret_cast<const char*>(tag), sizeof(tag));
  huge.append(64, '\x01');
  const std::string huge_path = TempPath("huge_tag.mat");
  WriteBytes(huge_path, huge);
  const bool huge_ok = ReadMatFile(huge_path, &arrays, &error);
  EXPECT_TRUE(!huge_ok || arrays.empty()) << "no variable can come out of a corrupt tag";

  // The real file cut in half: the compressed second variable is truncated.
  const std::string half_path = TempPath("truncated.mat");
  WriteBytes(half_path, real.substr(0, real.size() / 2));
  EXPECT_FALSE(ReadMatFile(half_path, &arrays, &error) && arrays.count("vals") == 1 &&
               arrays.count("ts") == 1)
      << "a truncated file must not give both variables";

  // Deterministic pseudo-random garbage after the header.
  std::string noise = real.substr(0, 128);
  uint32_t state = 12345;
  for (int i = 0; i < 4096; ++i) {
    state = state * 1664525u + 1013904223u;
    noise.push_back(static_cast<char>(state >> 24));
  }
  const std::string noise_path = TempPath("noise.mat");
  WriteBytes(noise_path, noise);
  const bool noise_ok = ReadMatFile(noise_path, &arrays, &error);
  if (!noise_ok) {
    EXPECT_THAT(error, HasSubstr(noise_path));
  }
}

}  // namespace
}  // namespace orientrack
