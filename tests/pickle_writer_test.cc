#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "io/pickle.h"
#include "tests/test_data.h"

namespace orientrack {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

std::string ReadText(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>());
}

bool FileExists(const std::string& path) {
  struct stat info;
  return stat(path.c_str(), &info) == 0;
}

template <typename T>
void Store(T value, uint8_t* out) {
  std::memcpy(out, &value, sizeof(T));
}

// A value exactly representable in every dtype, distinct per element and negative for signed
// types, so that a swapped index, order or byte order shows.
double ElementValue(DType dtype, int64_t flat) {
  switch (dtype) {
    case DType::kUint8:
      return static_cast<double>((flat * 7 + 3) % 256);
    case DType::kUint16:
      return static_cast<double>((flat * 517 + 3) % 65536);
    case DType::kInt16:
      return static_cast<double>(flat * 37 - 300);
    case DType::kInt32:
      return static_cast<double>(flat * 100003 - 7000000);
    case DType::kInt64:
      return static_cast<double>(flat * 1000000007 - 40000000000);
    case DType::kFloat32:
      return 0.25 * static_cast<double>(flat) - 1.5;
    case DType::kFloat64:
      return std::ldexp(1.0, -20) * static_cast<double>(flat) + 1.0e9;
  }
  return 0.0;
}

// Fills `array` so that the element at C-order position n is ElementValue(n), in its layout.
NdArray MakeArray(DType dtype, std::vector<int64_t> shape, bool fortran_order) {
  NdArray array;
  array.dtype = dtype;
  array.shape = std::move(shape);
  array.fortran_order = fortran_order;
  const int64_t count = array.NumElements();
  array.bytes.resize(static_cast<size_t>(count * DTypeSize(dtype)));
  std::vector<int64_t> index(array.shape.size(), 0);
  for (int64_t n = 0; n < count; ++n) {
    uint8_t* out = array.bytes.data() + array.Offset(index) * DTypeSize(dtype);
    const double value = ElementValue(dtype, n);
    switch (dtype) {
      case DType::kUint8:
        Store(static_cast<uint8_t>(value), out);
        break;
      case DType::kUint16:
        Store(static_cast<uint16_t>(value), out);
        break;
      case DType::kInt16:
        Store(static_cast<int16_t>(value), out);
        break;
      case DType::kInt32:
        Store(static_cast<int32_t>(value), out);
        break;
      case DType::kInt64:
        Store(static_cast<int64_t>(value), out);
        break;
      case DType::kFloat32:
        Store(static_cast<float>(value), out);
        break;
      case DType::kFloat64:
        Store(value, out);
        break;
    }
    for (size_t d = index.size(); d-- > 0;) {
      if (++index[d] < array.shape[d]) break;
      index[d] = 0;
    }
  }
  return array;
}

void ExpectValues(const NdArray& array, const std::string& what) {
  std::vector<int64_t> index(array.shape.size(), 0);
  for (int64_t n = 0; n < array.NumElements(); ++n) {
    ASSERT_EQ(array.At(index), ElementValue(array.dtype, n)) << what << " element " << n;
    for (size_t d = index.size(); d-- > 0;) {
      if (++index[d] < array.shape[d]) break;
      index[d] = 0;
    }
  }
}

bool Decode(const std::string& bytes, ArrayDict* arrays, std::string* error) {
  return ParsePickle(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), "memory", arrays,
                     error);
}

using Encoder = bool (*)(const ArrayDict&, std::string*, std::string*);

TEST(PickleWriter, RoundTripsEveryDTypeRankAndOrderAtBothProtocols) {
  const std::vector<std::vector<int64_t>> shapes = {{},        {5},          {3, 4}, {1, 6},
                                                    {2, 3, 4}, {4, 5, 3, 2}, {0, 3}, {2, 1, 3}};
  for (const Encoder encode : {&EncodePickleProtocol0, &EncodePickleProtocol4}) {
    for (DType dtype : {DType::kUint8, DType::kUint16, DType::kInt16, DType::kInt32, DType::kInt64,
                        DType::kFloat32, DType::kFloat64}) {
      for (const auto& shape : shapes) {
        for (bool fortran : {false, true}) {
          const NdArray array = MakeArray(dtype, shape, fortran);
          const std::string what = std::string(encode == &EncodePickleProtocol0 ? "p0 " : "p4 ") +
                                   DTypeName(dtype) + " " + array.ShapeString() +
                                   (fortran ? " F" : " C");
          ArrayDict arrays = {{"a", array}, {"ts", MakeArray(DType::kFloat64, {1, 3}, false)}};
          std::string bytes;
          std::string error;
          ASSERT_TRUE(encode(arrays, &bytes, &error)) << error;
          ArrayDict decoded;
          ASSERT_TRUE(Decode(bytes, &decoded, &error)) << what << ": " << error;
          ASSERT_EQ(decoded.size(), 2u) << what;
          const NdArray& back = decoded.at("a");
          EXPECT_EQ(back.dtype, dtype) << what;
          ASSERT_EQ(back.shape, shape) << what;
          // Same memory either way: numpy marks Fortran only what is not also C-contiguous.
          EXPECT_EQ(back.bytes, array.bytes) << what;
          ExpectValues(back, what);
          ExpectValues(decoded.at("ts"), what + " ts");
        }
      }
    }
  }
}

TEST(PickleWriter, CameraLayoutMirrorsPython2Opcodes) {
  ArrayDict camera = {{"cam", MakeArray(DType::kUint8, {240, 320, 3, 2}, true)},
                      {"ts", MakeArray(DType::kFloat64, {1, 2}, false)}};
  std::string bytes;
  std::string error;
  ASSERT_TRUE(EncodePickleProtocol0(camera, &bytes, &error)) << error;
  // The opcodes of the course files (compare `head -c 600 imuRaw1.p`), for uint8 and then for
  // the second array, which refers back to the memoized globals and strings.
  EXPECT_THAT(bytes, StartsWith("(dp0\nS'cam'\np1\ncnumpy.core.multiarray\n_reconstruct\np2\n"
                                "(cnumpy\nndarray\np3\n(I0\ntp4\nS'b'\np5\ntp6\nRp7\n(I1\n"
                                "(L240L\nL320L\nL3L\nL2L\ntp8\ncnumpy\ndtype\np9\n(S'u1'\np10\n"
                                "I0\nI1\ntp11\nRp12\n(I3\nS'|'\np13\nNNNI-1\nI-1\nI0\ntp14\n"
                                "bI01\nS'"));
  EXPECT_THAT(bytes, HasSubstr("'\np15\ntp16\nbsS'ts'\np17\ng2\n(g3\n(I0\ntp18\ng5\ntp19\nRp20\n"
                               "(I1\n(L1L\nL2L\ntp21\ng9\n(S'f8'\np22\nI0\nI1\ntp23\nRp24\n"
                               "(I3\nS'<'\np25\nNNNI-1\nI-1\nI0\ntp26\nbI00\nS'"));
  EXPECT_THAT(bytes, ::testing::EndsWith("'\np27\ntp28\nbs."));
  ArrayDict decoded;
  ASSERT_TRUE(Decode(bytes, &decoded, &error)) << error;
  EXPECT_EQ(decoded.at("cam").bytes, camera.at("cam").bytes);
  EXPECT_TRUE(decoded.at("cam").fortran_order);
}

TEST(PickleWriter, EscapesEveryByteLikePython2Repr) {
  NdArray all_bytes;
  all_bytes.dtype = DType::kUint8;
  all_bytes.shape = {256};
  for (int c = 0; c < 256; ++c) all_bytes.bytes.push_back(static_cast<uint8_t>(c));
  std::string bytes;
  std::string error;
  ASSERT_TRUE(EncodePickleProtocol0({{"x", all_bytes}}, &bytes, &error)) << error;
  std::string expected = "S'";
  for (int c = 0; c < 256; ++c) {
    if (c == '\\' || c == '\'') {
      expected += '\\';
      expected += static_cast<char>(c);
    } else if (c == '\t') {
      expected += "\\t";
    } else if (c == '\n') {
      expected += "\\n";
    } else if (c == '\r') {
      expected += "\\r";
    } else if (c < 0x20 || c >= 0x7f) {
      char hex[5];
      std::snprintf(hex, sizeof(hex), "\\x%02x", c);
      expected += hex;
    } else {
      expected += static_cast<char>(c);
    }
  }
  expected += "'\n";
  EXPECT_THAT(bytes, HasSubstr("bI00\n" + expected + "p"));
  ArrayDict decoded;
  ASSERT_TRUE(Decode(bytes, &decoded, &error)) << error;
  EXPECT_EQ(decoded.at("x").bytes, all_bytes.bytes);

  // Python 2 switches to double quotes when the text holds ' but no ".
  NdArray quote;
  quote.dtype = DType::kUint8;
  quote.shape = {2};
  quote.bytes = {'\'', 'a'};
  ASSERT_TRUE(EncodePickleProtocol0({{"it's", quote}}, &bytes, &error)) << error;
  EXPECT_THAT(bytes, StartsWith("(dp0\nS\"it's\"\np1\n"));
  EXPECT_THAT(bytes, HasSubstr("bI00\nS\"'a\"\np"));
  ASSERT_TRUE(Decode(bytes, &decoded, &error)) << error;
  EXPECT_EQ(decoded.at("it's").bytes, quote.bytes);
}

TEST(PickleWriter, ReEncodingCourseFilesReproducesTheirBytes) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  // viconRotN.p are the course's own files; their keys are in sorted order, as ours are.
  for (int n : {1, 6}) {
    const std::string path = testing::SharedDataPath("ece276a/viconRot" + std::to_string(n) + ".p");
    ArrayDict arrays;
    std::string error;
    ASSERT_TRUE(ReadPickleFile(path, &arrays, &error)) << error;
    std::string bytes;
    ASSERT_TRUE(EncodePickleProtocol0(arrays, &bytes, &error)) << error;
    EXPECT_TRUE(bytes == ReadText(path)) << path << " re-encodes to different bytes";
  }
  // imuRaw1.p holds 'vals' before 'ts'; every variant re-encodes to the same bytes as it does.
  ArrayDict original;
  std::string error;
  ASSERT_TRUE(ReadPickleFile(testing::SharedDataPath("ece276a/imuRaw1.p"), &original, &error));
  std::string expected;
  ASSERT_TRUE(EncodePickleProtocol0(original, &expected, &error)) << error;
  EXPECT_EQ(expected.size(), ReadText(testing::SharedDataPath("ece276a/imuRaw1.p")).size());
  for (const char* name : {"imuRaw1_protocol2.p", "imuRaw1_protocol4.p", "imuRaw1_protocol5.p"}) {
    ArrayDict variant;
    ASSERT_TRUE(ReadPickleFile(testing::SharedDataPath(std::string("pickle_variants/") + name),
                               &variant, &error))
        << error;
    std::string bytes;
    ASSERT_TRUE(EncodePickleProtocol0(variant, &bytes, &error)) << error;
    EXPECT_TRUE(bytes == expected) << name;
  }
}

TEST(PickleWriter, BareArrayIsWrittenWithoutDict) {
  const NdArray ts = MakeArray(DType::kFloat64, {1, 4}, false);
  std::string bytes;
  std::string error;
  ASSERT_TRUE(EncodePickleProtocol0({{"", ts}}, &bytes, &error)) << error;
  EXPECT_THAT(bytes, StartsWith("cnumpy.core.multiarray\n_reconstruct\np0\n"));
  EXPECT_THAT(bytes, ::testing::EndsWith("b."));
  ArrayDict decoded;
  ASSERT_TRUE(Decode(bytes, &decoded, &error)) << error;
  ASSERT_EQ(decoded.count(""), 1u);
  EXPECT_EQ(decoded.at("").bytes, ts.bytes);
}

TEST(PickleWriter, WritesFileAtomicallyAndReadsBack) {
  const std::string folder = ::testing::TempDir() + "/pickle_writer_test";
  std::filesystem::create_directories(folder);
  const std::string path = folder + "/cam1.p";
  std::remove(path.c_str());
  const ArrayDict camera = {{"cam", MakeArray(DType::kUint8, {240, 320, 3, 4}, true)},
                            {"ts", MakeArray(DType::kFloat64, {1, 4}, false)}};
  std::string error;
  ASSERT_TRUE(WritePickleProtocol0(path, camera, &error)) << error;
  ArrayDict back;
  ASSERT_TRUE(ReadPickleFile(path, &back, &error)) << error;
  EXPECT_EQ(back.at("cam").shape, (std::vector<int64_t>{240, 320, 3, 4}));
  EXPECT_EQ(back.at("cam").bytes, camera.at("cam").bytes);
  ExpectValues(back.at("ts"), "ts");
  // Only the final file is left behind.
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    ++files;
    EXPECT_EQ(entry.path().filename(), "cam1.p");
  }
  EXPECT_EQ(files, 1);
  std::filesystem::remove_all(folder);
}

TEST(PickleWriter, RejectsArrayWhoseBytesDoNotMatchItsShape) {
  NdArray bad = MakeArray(DType::kUint16, {6, 10}, true);
  bad.bytes.pop_back();
  const std::string path = ::testing::TempDir() + "/bad_shape.p";
  std::remove(path.c_str());
  std::string error;
  EXPECT_FALSE(WritePickleProtocol0(path, {{"vals", bad}}, &error));
  EXPECT_EQ(error,
            path + ": key 'vals': shape (6, 10) of u2 needs 120 bytes but the array holds 119");
  EXPECT_FALSE(FileExists(path));
  EXPECT_FALSE(FileExists(path + ".tmp." + std::to_string(getpid())));

  NdArray negative = MakeArray(DType::kFloat64, {2}, false);
  negative.shape = {-2};
  std::string bytes;
  EXPECT_FALSE(EncodePickleProtocol0({{"x", negative}}, &bytes, &error));
  EXPECT_THAT(error, HasSubstr("negative extent"));
}

TEST(PickleWriter, ReportsUnwritableFolder) {
  std::string error;
  EXPECT_FALSE(WritePickleProtocol0("/nonexistent_folder_for_test/cam.p",
                                    {{"ts", MakeArray(DType::kFloat64, {1, 2}, false)}}, &error));
  EXPECT_THAT(error, StartsWith("/nonexistent_folder_for_test/cam.p: "));
}

std::string FromHex(const std::string& hex) {
  std::string bytes;
  for (size_t i = 0; i + 1 < hex.size(); i += 2) {
    bytes += static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16));
  }
  return bytes;
}

// Expected bytes from Python 3.11 + numpy 1.24: pickle.dumps({'cam': np.arange(24,
// dtype=np.uint8).reshape(2, 3, 2, 2), 'ts': np.array([[0.5, 1.5]])}, protocol=4).hex().
TEST(PickleWriter, ProtocolFourReproducesPythonBytesForADictOfArrays) {
  NdArray cam;
  cam.dtype = DType::kUint8;
  cam.shape = {2, 3, 2, 2};
  for (int i = 0; i < 24; ++i) cam.bytes.push_back(static_cast<uint8_t>(i));
  NdArray ts;
  ts.dtype = DType::kFloat64;
  ts.shape = {1, 2};
  ts.bytes.resize(16);
  Store(0.5, ts.bytes.data());
  Store(1.5, ts.bytes.data() + 8);
  std::string bytes;
  std::string error;
  ASSERT_TRUE(EncodePickleProtocol4({{"cam", cam}, {"ts", ts}}, &bytes, &error)) << error;
  EXPECT_EQ(
      bytes,
      FromHex(
          "8004950a010000000000007d94288c0363616d948c156e756d70792e636f72652e6d756c7469617272617994"
          "8c0c5f7265636f6e7374727563749493948c056e756d7079948c076e6461727261799493944b008594430162"
          "9487945294284b01284b024b034b024b02749468058c0564747970659493948c02753194898887945294284b"
          "038c017c944e4e4e4affffffff4affffffff4b00749462894318000102030405060708090a0b0c0d0e0f1011"
          "121314151617947494628c02747394680468074b008594680987945294284b014b014b028694680e8c026638"
          "94898887945294284b038c013c944e4e4e4affffffff4affffffff4b00749462894310000000000000e03f00"
          "0000000000f83f94749462752e"));
}

// pickle.dumps({'e': np.zeros((0, 300, 70000, 3000000000), np.uint8)}, protocol=4): extents as
// BININT1, BININT2, BININT and LONG1, a lone item with SETITEM.
TEST(PickleWriter, ProtocolFourEncodesIntsOfEveryWidthAsPythonDoes) {
  NdArray empty;
  empty.dtype = DType::kUint8;
  empty.shape = {0, 300, 70000, 3000000000};
  std::string bytes;
  std::string error;
  ASSERT_TRUE(EncodePickleProtocol4({{"e", empty}}, &bytes, &error)) << error;
  EXPECT_EQ(
      bytes,
      FromHex(
          "8004959f000000000000007d948c0165948c156e756d70792e636f72652e6d756c74696172726179948c0c5f"
          "7265636f6e7374727563749493948c056e756d7079948c076e6461727261799493944b008594430162948794"
          "5294284b01284b004d2c014a701101008a05005ed0b200749468058c0564747970659493948c027531948988"
          "87945294284b038c017c944e4e4e4affffffff4affffffff4b0074946289430094749462732e"));
  ArrayDict decoded;
  ASSERT_TRUE(Decode(bytes, &decoded, &error)) << error;
  EXPECT_EQ(decoded.at("e").shape, empty.shape);
}

// A payload of 64 KiB or more leaves the frame: FRAME, BINBYTES header and data outside it,
// then a new FRAME for the rest (pickle.dumps({'x': np.zeros(70000, np.uint8)}, protocol=4)).
TEST(PickleWriter, ProtocolFourWritesLargeDataOutsideFramesAsPythonDoes) {
  NdArray zeros;
  zeros.dtype = DType::kUint8;
  zeros.shape = {70000};
  zeros.bytes.assign(70000, 0);
  std::string bytes;
  std::string error;
  ASSERT_TRUE(EncodePickleProtocol4({{"x", zeros}}, &bytes, &error)) << error;
  const std::string expected =
      FromHex(
          "8004958a000000000000007d948c0178948c156e756d70792e636f72652e6d756c74696172726179"
          "948c0c5f7265636f6e7374727563749493948c056e756d7079948c076e646172726179949394"
          "4b0085944301629487945294284b014a70110100859468058c0564747970659493948c02753194"
          "898887945294284b038c017c944e4e4e4affffffff4affffffff4b00749462894270110100") +
      std::string(70000, '\0') + FromHex("95060000000000000094749462732e");
  EXPECT_TRUE(bytes == expected) << "got " << bytes.size() << " bytes, expected "
                                 << expected.size();
}

// pickle.dumps(np.array([1.0, -2.0]), protocol=4).
TEST(PickleWriter, ProtocolFourBareArrayIsWrittenWithoutDict) {
  NdArray pair;
  pair.dtype = DType::kFloat64;
  pair.shape = {2};
  pair.bytes.resize(16);
  Store(1.0, pair.bytes.data());
  Store(-2.0, pair.bytes.data() + 8);
  std::string bytes;
  std::string error;
  ASSERT_TRUE(EncodePickleProtocol4({{"", pair}}, &bytes, &error)) << error;
  EXPECT_EQ(
      bytes,
      FromHex(
          "80049598000000000000008c156e756d70792e636f72652e6d756c74696172726179948c0c5f7265636f6e73"
          "74727563749493948c056e756d7079948c076e6461727261799493944b0085944301629487945294284b014b"
          "02859468038c0564747970659493948c02663894898887945294284b038c013c944e4e4e4affffffff4affff"
          "ffff4b00749462894310000000000000f03f00000000000000c0947494622e"));
}

// A camera file: u1 (240, 320, 3, K) frames and f8 (1, K) timestamps read back exactly, in a
// file of the raw bytes plus a header (the protocol 0 file is 2.5 times the raw bytes).
TEST(PickleWriter, ProtocolFourCameraFileIsRawBytesPlusSmallHeader) {
  const std::string folder = ::testing::TempDir() + "/pickle_writer_p4_test";
  std::filesystem::create_directories(folder);
  const std::string path = folder + "/cam1.p";
  std::remove(path.c_str());
  const ArrayDict camera = {{"cam", MakeArray(DType::kUint8, {240, 320, 3, 12}, false)},
                            {"ts", MakeArray(DType::kFloat64, {1, 12}, false)}};
  std::string error;
  ASSERT_TRUE(WritePickleProtocol4(path, camera, &error)) << error;
  ArrayDict back;
  ASSERT_TRUE(ReadPickleFile(path, &back, &error)) << error;
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back.at("cam").dtype, DType::kUint8);
  EXPECT_EQ(back.at("cam").shape, (std::vector<int64_t>{240, 320, 3, 12}));
  EXPECT_EQ(back.at("cam").bytes, camera.at("cam").bytes);
  ExpectValues(back.at("cam"), "cam");
  EXPECT_EQ(back.at("ts").shape, (std::vector<int64_t>{1, 12}));
  ExpectValues(back.at("ts"), "ts");
  const uint64_t raw_bytes = 240 * 320 * 3 * 12 + 8 * 12;
  const uint64_t file_bytes = std::filesystem::file_size(path);
  EXPECT_GE(file_bytes, raw_bytes);
  EXPECT_LE(file_bytes, raw_bytes + 400);
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    ++files;
    EXPECT_EQ(entry.path().filename(), "cam1.p");
  }
  EXPECT_EQ(files, 1);
  std::filesystem::remove_all(folder);
}

TEST(PickleWriter, ProtocolFourReEncodingPythonFilesReproducesTheirBytes) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  // A bare float64 array as Python 3 saved it: the same bytes.
  const std::string bare =
      testing::SharedDataPath("pickle_variants/viconRot1_ts_bare_array_protocol4.p");
  ArrayDict arrays;
  std::string error;
  ASSERT_TRUE(ReadPickleFile(bare, &arrays, &error)) << error;
  std::string bytes;
  ASSERT_TRUE(EncodePickleProtocol4(arrays, &bytes, &error)) << error;
  EXPECT_TRUE(bytes == ReadText(bare)) << bare << " re-encodes to different bytes";
  // imuRaw1 (Fortran-order uint16 'vals' before 'ts'): Python keeps that order, ours sorts the
  // keys; the same opcodes otherwise, so the same size and values.
  const std::string imu = testing::SharedDataPath("pickle_variants/imuRaw1_protocol4.p");
  ASSERT_TRUE(ReadPickleFile(imu, &arrays, &error)) << error;
  ASSERT_TRUE(EncodePickleProtocol4(arrays, &bytes, &error)) << error;
  EXPECT_EQ(bytes.size(), ReadText(imu).size());
  ArrayDict decoded;
  ASSERT_TRUE(Decode(bytes, &decoded, &error)) << error;
  EXPECT_EQ(decoded.at("vals").bytes, arrays.at("vals").bytes);
  EXPECT_TRUE(decoded.at("vals").fortran_order);
  EXPECT_EQ(decoded.at("ts").bytes, arrays.at("ts").bytes);
}

TEST(PickleWriter, ProtocolFourRejectsArrayWhoseBytesDoNotMatchItsShape) {
  NdArray bad = MakeArray(DType::kUint8, {2, 3, 3, 2}, false);
  bad.bytes.pop_back();
  const std::string path = ::testing::TempDir() + "/bad_shape_p4.p";
  std::remove(path.c_str());
  std::string error;
  EXPECT_FALSE(WritePickleProtocol4(path, {{"cam", bad}}, &error));
  EXPECT_EQ(error,
            path + ": key 'cam': shape (2, 3, 3, 2) of u1 needs 36 bytes but the array holds 35");
  EXPECT_FALSE(FileExists(path));
  EXPECT_FALSE(WritePickleProtocol4("/nonexistent_folder_for_test/cam.p",
                                    {{"ts", MakeArray(DType::kFloat64, {1, 2}, false)}}, &error));
  EXPECT_THAT(error, StartsWith("/nonexistent_folder_for_test/cam.p: "));
}

}  // namespace
}  // namespace orientrack
