#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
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

std::vector<uint8_t> ReadBytes(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(file),
                              std::istreambuf_iterator<char>());
}

bool Parse(const std::string& bytes, ArrayDict* arrays, std::string* error) {
  return ParsePickle(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), "evil.p", arrays,
                     error);
}

// The error for a pickle that must be rejected (an empty string when it was accepted).
std::string RejectionOf(const std::string& bytes) {
  ArrayDict arrays;
  std::string error;
  if (Parse(bytes, &arrays, &error)) return "";
  return error;
}

std::string FixturePath(const std::string& name) {
  return std::string(ORIENTRACK_SOURCE_DIR) + "/tests/data/pickle/" + name;
}

// Every element of two arrays, compared through At() so that memory order does not matter.
void ExpectSameValues(const NdArray& expected, const NdArray& actual, const std::string& what) {
  ASSERT_EQ(expected.dtype, actual.dtype) << what;
  ASSERT_EQ(expected.shape, actual.shape) << what;
  ASSERT_EQ(expected.bytes.size(), actual.bytes.size()) << what;
  std::vector<int64_t> index(expected.shape.size(), 0);
  for (int64_t n = 0; n < expected.NumElements(); ++n) {
    const double a = expected.At(index);
    const double b = actual.At(index);
    if (!(a == b || (a != a && b != b))) {
      FAIL() << what << ": element " << n << " differs: " << a << " vs " << b;
    }
    for (size_t d = index.size(); d-- > 0;) {  // next C-order index
      if (++index[d] < expected.shape[d]) break;
      index[d] = 0;
    }
  }
}

// --- The course's protocol 0 files -------------------------------------------------------------

TEST(PickleReader, ProtocolZeroDictOfArraysMatchesKnownValues) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  ArrayDict arrays;
  std::string error;
  ASSERT_TRUE(ReadPickleFile(testing::SharedDataPath("ece276a/imuRaw1.p"), &arrays, &error))
      << error;
  ASSERT_EQ(arrays.size(), 2u);
  const NdArray& vals = arrays.at("vals");
  EXPECT_EQ(vals.dtype, DType::kUint16);
  EXPECT_EQ(vals.shape, (std::vector<int64_t>{6, 5645}));
  EXPECT_TRUE(vals.fortran_order);
  // Decoded by hand from the file's escaped bytes.
  const double first[6] = {511, 501, 605, 370, 374, 376};
  const double middle[6] = {506, 495, 614, 377, 373, 376};
  const double last[6] = {511, 500, 606, 369, 373, 375};
  for (int row = 0; row < 6; ++row) {
    EXPECT_EQ(vals.At2(row, 0), first[row]) << row;
    EXPECT_EQ(vals.At2(row, 1000), middle[row]) << row;
    EXPECT_EQ(vals.At2(row, 5644), last[row]) << row;
  }
  const NdArray& ts = arrays.at("ts");
  EXPECT_EQ(ts.dtype, DType::kFloat64);
  EXPECT_EQ(ts.shape, (std::vector<int64_t>{1, 5645}));
  EXPECT_EQ(ts.At2(0, 0), 1296636783.735697);
  EXPECT_EQ(ts.At2(0, 1), 1296636783.745508);
  EXPECT_EQ(ts.At2(0, 5644), 1296636840.203374);
}

TEST(PickleReader, ProtocolZeroViconRotationsMatchKnownValues) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  ArrayDict arrays;
  std::string error;
  ASSERT_TRUE(ReadPickleFile(testing::SharedDataPath("ece276a/viconRot1.p"), &arrays, &error))
      << error;
  const NdArray& rots = arrays.at("rots");
  EXPECT_EQ(rots.dtype, DType::kFloat64);
  EXPECT_EQ(rots.shape, (std::vector<int64_t>{3, 3, 5561}));
  const double r0[3][3] = {{0.9999263298991553, -0.0045399062668217294, -0.011257176621780532},
                           {0.004557965814180941, 0.9999883655753891, 0.0015791331479019471},
                           {0.011249876534533488, -0.0016303266392099559, 0.9999353890692174}};
  const double r2000[3][3] = {{-0.00950553716573998, -0.04405586983583437, -0.9989838462638915},
                              {-0.0034523536513423104, 0.9990244727806395, -0.04402481163652072},
                              {0.9999488617011656, 0.003030366046055483, -0.009648360698590965}};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      EXPECT_EQ(rots.At({i, j, 0}), r0[i][j]) << i << "," << j;
      EXPECT_EQ(rots.At({i, j, 2000}), r2000[i][j]) << i << "," << j;
    }
  }
  const NdArray& ts = arrays.at("ts");
  EXPECT_EQ(ts.shape, (std::vector<int64_t>{1, 5561}));
  EXPECT_EQ(ts.At2(0, 0), 1296636783.574389);
  EXPECT_EQ(ts.At2(0, 5560), 1296636839.192742);
}

TEST(PickleReader, EveryCourseFileLoadsWithConsistentShapes) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  for (int n : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13}) {
    const std::string path = testing::SharedDataPath("ece276a/imuRaw" + std::to_string(n) + ".p");
    ArrayDict arrays;
    std::string error;
    ASSERT_TRUE(ReadPickleFile(path, &arrays, &error)) << error;
    ASSERT_EQ(arrays.count("vals"), 1u) << path;
    ASSERT_EQ(arrays.count("ts"), 1u) << path;
    const NdArray& vals = arrays.at("vals");
    const NdArray& ts = arrays.at("ts");
    EXPECT_EQ(vals.dtype, DType::kUint16) << path;
    ASSERT_EQ(vals.Rank(), 2) << path;
    EXPECT_EQ(vals.shape[0], 6) << path;
    EXPECT_GT(vals.shape[1], 1000) << path;
    EXPECT_EQ(ts.shape, (std::vector<int64_t>{1, vals.shape[1]})) << path;
    // Raw 10-bit counts and Unix-second timestamps.
    EXPECT_LT(vals.At2(2, 0), 1024) << path;
    EXPECT_GT(ts.At2(0, 0), 1.2e9) << path;
  }
  for (int n = 1; n <= 9; ++n) {
    const std::string path = testing::SharedDataPath("ece276a/viconRot" + std::to_string(n) + ".p");
    ArrayDict arrays;
    std::string error;
    ASSERT_TRUE(ReadPickleFile(path, &arrays, &error)) << error;
    const NdArray& rots = arrays.at("rots");
    EXPECT_EQ(rots.dtype, DType::kFloat64) << path;
    ASSERT_EQ(rots.Rank(), 3) << path;
    EXPECT_EQ(rots.shape[0], 3) << path;
    EXPECT_EQ(rots.shape[1], 3) << path;
    EXPECT_EQ(arrays.at("ts").shape, (std::vector<int64_t>{1, rots.shape[2]})) << path;
  }
}

// --- Python 3 re-saves --------------------------------------------------------------------------

TEST(PickleReader, ProtocolVariantsGiveValuesIdenticalToOriginals) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  ArrayDict imu;
  ArrayDict vicon;
  std::string error;
  ASSERT_TRUE(ReadPickleFile(testing::SharedDataPath("ece276a/imuRaw1.p"), &imu, &error)) << error;
  ASSERT_TRUE(ReadPickleFile(testing::SharedDataPath("ece276a/viconRot1.p"), &vicon, &error))
      << error;
  for (const char* name : {"imuRaw1_protocol2.p", "imuRaw1_protocol4.p", "imuRaw1_protocol5.p"}) {
    ArrayDict variant;
    ASSERT_TRUE(ReadPickleFile(testing::SharedDataPath(std::string("pickle_variants/") + name),
                               &variant, &error))
        << error;
    ASSERT_EQ(variant.size(), 2u) << name;
    ExpectSameValues(imu.at("vals"), variant.at("vals"), std::string(name) + " vals");
    ExpectSameValues(imu.at("ts"), variant.at("ts"), std::string(name) + " ts");
    // Same memory layout too: Fortran vals stays Fortran.
    EXPECT_EQ(variant.at("vals").fortran_order, imu.at("vals").fortran_order) << name;
    EXPECT_EQ(variant.at("vals").bytes, imu.at("vals").bytes) << name;
  }
  ArrayDict numpy2;
  ASSERT_TRUE(ReadPickleFile(
      testing::SharedDataPath("pickle_variants/viconRot1_protocol2_numpy2.p"), &numpy2, &error))
      << error;
  ExpectSameValues(vicon.at("rots"), numpy2.at("rots"), "numpy2 rots");
  ExpectSameValues(vicon.at("ts"), numpy2.at("ts"), "numpy2 ts");

  ArrayDict bare;
  ASSERT_TRUE(
      ReadPickleFile(testing::SharedDataPath("pickle_variants/viconRot1_ts_bare_array_protocol4.p"),
                     &bare, &error))
      << error;
  ASSERT_EQ(bare.size(), 1u);
  ASSERT_EQ(bare.count(""), 1u);
  ExpectSameValues(vicon.at("ts"), bare.at(""), "bare ts");
}

// Fixtures written by Python 3's pickler at protocols 0-5 through stand-ins that reduce exactly
// as numpy 1 (numpy.core) and numpy 2 (numpy._core) do (fuzz/corpus/pickle/_generate_corpus.py).
// Element i in C order is value(i): floats 0.5 i - 3.25, signed 7 i - 40, unsigned 3 i mod 2^bits.
double GeneratedValue(DType dtype, int64_t i) {
  switch (dtype) {
    case DType::kFloat32:
    case DType::kFloat64:
      return 0.5 * static_cast<double>(i) - 3.25;
    case DType::kInt16:
    case DType::kInt32:
    case DType::kInt64:
      return static_cast<double>(7 * i - 40);
    case DType::kUint8:
      return static_cast<double>((3 * i) % 256);
    case DType::kUint16:
      return static_cast<double>((3 * i) % 65536);
  }
  return 0.0;
}

void ExpectGeneratedValues(const NdArray& array, const std::string& what) {
  std::vector<int64_t> index(array.shape.size(), 0);
  for (int64_t n = 0; n < array.NumElements(); ++n) {
    ASSERT_EQ(array.At(index), GeneratedValue(array.dtype, n)) << what << " element " << n;
    for (size_t d = index.size(); d-- > 0;) {
      if (++index[d] < array.shape[d]) break;
      index[d] = 0;
    }
  }
}

struct ExpectedArray {
  const char* key;
  DType dtype;
  std::vector<int64_t> shape;
};

TEST(PickleReader, EveryProtocolDTypeByteOrderAndLayoutDecodes) {
  const std::vector<ExpectedArray> expected = {
      {"vals", DType::kUint16, {6, 7}},  // Fortran
      {"ts", DType::kFloat64, {1, 7}},
      {"cam", DType::kUint8, {4, 5, 3, 2}},  // Fortran, rank 4 like camera files
      {"big", DType::kInt32, {2, 3, 4}},     // big-endian
      {"f32", DType::kFloat32, {5}},
      {"i16", DType::kInt16, {3, 2}},  // big-endian, Fortran
      {"i64", DType::kInt64, {2, 2}},
      {"scalar", DType::kFloat64, {}},  // 0-d array
  };
  for (const char* numpy : {"np1", "np2"}) {
    for (int protocol = 0; protocol <= 5; ++protocol) {
      const std::string name = "mixed_p" + std::to_string(protocol) + "_" + numpy + ".p";
      ArrayDict arrays;
      std::string error;
      ASSERT_TRUE(ReadPickleFile(FixturePath(name), &arrays, &error)) << error;
      for (const ExpectedArray& e : expected) {
        ASSERT_EQ(arrays.count(e.key), 1u) << name << " " << e.key;
        const NdArray& array = arrays.at(e.key);
        EXPECT_EQ(array.dtype, e.dtype) << name << " " << e.key;
        ASSERT_EQ(array.shape, e.shape) << name << " " << e.key;
        ExpectGeneratedValues(array, name + " " + e.key);
      }
      EXPECT_TRUE(arrays.at("vals").fortran_order) << name;
      EXPECT_TRUE(arrays.at("cam").fortran_order) << name;
      EXPECT_FALSE(arrays.at("big").fortran_order) << name;
      // Python numbers become 0-d f8 arrays; the string value is skipped.
      ASSERT_EQ(arrays.count("count"), 1u) << name;
      EXPECT_EQ(arrays.at("count").Rank(), 0) << name;
      EXPECT_EQ(arrays.at("count").At({}), 3.0) << name;
      EXPECT_EQ(arrays.at("rate").At({}), 100.5) << name;
      EXPECT_EQ(arrays.count("name"), 0u) << name;
      EXPECT_EQ(arrays.size(), expected.size() + 2) << name;

      ArrayDict bare;
      const std::string bare_name = "bare_p" + std::to_string(protocol) + "_" + numpy + ".p";
      ASSERT_TRUE(ReadPickleFile(FixturePath(bare_name), &bare, &error)) << error;
      ASSERT_EQ(bare.count(""), 1u) << bare_name;
      EXPECT_EQ(bare.at("").shape, (std::vector<int64_t>{1, 9})) << bare_name;
      ExpectGeneratedValues(bare.at(""), bare_name);
    }
  }
}

TEST(PickleReader, HandWrittenProtocolZeroWithEscapesAndScalars) {
  // Every escape Python's escape_decode knows, in a key; an int, a long, a float and a bool.
  const std::string bytes =
      "(dp0\nS'a\\'b\\\\c\\x41\\n\\t\\101'\np1\nI7\nsS\"q'\"\np2\nL-12L\nsS'f'\np3\nF2.5\n"
      "sS'yes'\np4\nI01\nsS'none'\np5\nNs.";
  ArrayDict arrays;
  std::string error;
  ASSERT_TRUE(Parse(bytes, &arrays, &error)) << error;
  ASSERT_EQ(arrays.count("a'b\\cA\n\tA"), 1u);
  EXPECT_EQ(arrays.at("a'b\\cA\n\tA").At({}), 7.0);
  EXPECT_EQ(arrays.at("q'").At({}), -12.0);
  EXPECT_EQ(arrays.at("f").At({}), 2.5);
  EXPECT_EQ(arrays.at("yes").At({}), 1.0);
  EXPECT_EQ(arrays.count("none"), 0u);
}

// --- Hostile input ------------------------------------------------------------------------------

TEST(PickleReader, RejectsGlobalOutsideNumpyReconstruct) {
  const std::string os_system = "(dp0\nS'ab'\np1\ncos\nsystem\np2\n(S'echo owned'\ntRs.";
  EXPECT_EQ(RejectionOf(os_system),
            "evil.p: byte 14: GLOBAL 'os system' is not allowed (only numpy array globals are)");

  // Protocol 4 STACK_GLOBAL of builtins.eval.
  const std::string eval = std::string("\x80\x04\x95\x1d\x00\x00\x00\x00\x00\x00\x00", 11) +
                           "\x8c\x08"
                           "builtins\x94\x8c\x04"
                           "eval\x94\x93\x94\x8c\x05"
                           "1+1\x94\x85R.";
  const std::string eval_error = RejectionOf(eval);
  EXPECT_THAT(eval_error, StartsWith("evil.p: byte 29: STACK_GLOBAL 'builtins eval'"));
  EXPECT_THAT(eval_error, HasSubstr("not allowed"));

  // Protocol 2 GLOBAL of subprocess.Popen.
  const std::string popen =
      "\x80\x02"
      "csubprocess\nPopen\nq\x01(S'ls'\ntR.";
  EXPECT_THAT(RejectionOf(popen),
              StartsWith("evil.p: byte 2: GLOBAL 'subprocess Popen' is not allowed"));

  // A numpy-looking module that is not on the list.
  EXPECT_THAT(RejectionOf("cnumpy\nload\n(S'x'\ntR."), HasSubstr("GLOBAL 'numpy load'"));
  // INST and OBJ instantiate classes: refused even with a harmless-looking name.
  EXPECT_THAT(RejectionOf("(ios\nsystem\nS'ls'\n."), HasSubstr("byte 1: INST 'os system'"));
  EXPECT_THAT(RejectionOf("(cnumpy\nndarray\no."), HasSubstr("OBJ is not supported"));
}

TEST(PickleReader, RejectsReduceOfAllowlistedCallableWithWrongArguments) {
  // numpy.dtype with one int argument.
  EXPECT_THAT(RejectionOf("cnumpy\ndtype\n(I1\ntR."),
              HasSubstr("byte 18: REDUCE of numpy.dtype: expected arguments (str, bool, bool), "
                        "got (int)"));
  // _reconstruct whose subtype is not numpy.ndarray.
  EXPECT_THAT(RejectionOf("cnumpy.core.multiarray\n_reconstruct\n(cnumpy\ndtype\n(I0\ntS'b'\ntR."),
              HasSubstr("REDUCE of numpy _reconstruct: expected arguments (numpy.ndarray"));
  // Calling numpy.ndarray directly.
  EXPECT_THAT(RejectionOf("cnumpy\nndarray\n(I0\ntR."),
              HasSubstr("REDUCE of numpy.ndarray is not allowed"));
  // _codecs.encode to another codec.
  EXPECT_THAT(RejectionOf("c_codecs\nencode\n(Vx\nVrot13\ntR."),
              HasSubstr("encoding 'rot13' is not supported"));
  // REDUCE of something that is not a global at all.
  EXPECT_THAT(RejectionOf("I1\n(tR."), HasSubstr("REDUCE of a int"));
  // An unsupported dtype.
  EXPECT_THAT(RejectionOf("cnumpy\ndtype\n(S'c16'\nI0\nI1\ntR."),
              HasSubstr("dtype 'c16' is not supported"));
  // BUILD of a dict (would be __setstate__ of an arbitrary object).
  EXPECT_THAT(RejectionOf("(d(dbs."), HasSubstr("BUILD of a dict is not supported"));
}

// The course layout for one f8 array of shape `shape_text` whose data string holds `data_bytes`
// escaped bytes.
std::string ProtocolZeroArray(const std::string& shape_text, const std::string& escaped_data) {
  return "(dp0\nS'x'\np1\ncnumpy.core.multiarray\n_reconstruct\np2\n(cnumpy\nndarray\np3\n(I0\n"
         "tp4\nS'b'\np5\ntp6\nRp7\n(I1\n(" +
         shape_text +
         "tp8\ncnumpy\ndtype\np9\n(S'f8'\np10\n"
         "I0\nI1\ntp11\nRp12\n(I3\nS'<'\np13\nNNNI-1\nI-1\nI0\ntp14\nbI00\nS'" +
         escaped_data + "'\np15\ntp16\nbs.";
}

TEST(PickleReader, NumpyScalarsAndEmptyBytesDecode) {
  // numpy.float64(1.5) as Python 2 pickles it, and an empty array whose data Python 3 writes as
  // bytes() below protocol 3.
  const std::string scalar =
      "(dp0\nS'x'\np1\ncnumpy.core.multiarray\nscalar\np2\n(cnumpy\ndtype\np3\n(S'f8'\np4\n"
      "I0\nI1\ntp5\nRp6\n(I3\nS'<'\np7\nNNNI-1\nI-1\nI0\ntp8\nb"
      "S'\\x00\\x00\\x00\\x00\\x00\\x00\\xf8?'\np9\ntp10\nRp11\ns.";
  ArrayDict arrays;
  std::string error;
  ASSERT_TRUE(Parse(scalar, &arrays, &error)) << error;
  EXPECT_EQ(arrays.at("x").Rank(), 0);
  EXPECT_EQ(arrays.at("x").At({}), 1.5);

  std::string empty = ProtocolZeroArray("L0L\n", "");
  const size_t data = empty.find("S''\np15");
  ASSERT_NE(data, std::string::npos);
  empty.replace(data, 4, "c__builtin__\nbytes\n(tR");  // S''\n becomes bytes()
  ASSERT_TRUE(Parse(empty, &arrays, &error)) << error;
  EXPECT_EQ(arrays.at("x").shape, (std::vector<int64_t>{0}));
  EXPECT_TRUE(arrays.at("x").bytes.empty());
  EXPECT_THAT(RejectionOf("c__builtin__\nbytes\n(I5\ntR."),
              HasSubstr("REDUCE of __builtin__.bytes: expected no arguments, got (int)"));
}

TEST(PickleReader, RejectsShapeLargerThanTheData) {
  const std::string sane = ProtocolZeroArray("L1L\n", "\\x00\\x00\\x00\\x00\\x00\\x00\\xf0?");
  ArrayDict arrays;
  std::string error;
  ASSERT_TRUE(Parse(sane, &arrays, &error)) << error;
  EXPECT_EQ(arrays.at("x").At({0}), 1.0);

  // 10^12 elements declared in a file of well under 1 kB: an error, not an allocation.
  const std::string huge = ProtocolZeroArray("L1000000L\nL1000000L\n", std::string(600, 'a'));
  ASSERT_LT(huge.size(), 1024u);
  EXPECT_THAT(RejectionOf(huge),
              HasSubstr("BUILD of numpy.ndarray: shape (1000000, 1000000) of f8 needs "
                        "8000000000000 bytes but the data holds 600"));
  // Products that overflow 64 bits.
  EXPECT_THAT(RejectionOf(ProtocolZeroArray("L4611686018427387904L\nL4L\n", "")),
              HasSubstr("overflows 64-bit sizes"));
  EXPECT_THAT(RejectionOf(ProtocolZeroArray("L2305843009213693952L\n", "")),
              HasSubstr("overflows 64-bit sizes"));
  EXPECT_THAT(RejectionOf(ProtocolZeroArray("L-1L\n", "")), HasSubstr("non-negative"));
  // A length prefix beyond the end of the file.
  EXPECT_THAT(RejectionOf(std::string("\x80\x04\x8e\xff\xff\xff\xff\xff\xff\xff\x7f", 11)),
              HasSubstr("byte 2: BINBYTES8 declares 9223372036854775807 bytes"));
  EXPECT_THAT(RejectionOf(std::string("\x80\x04\x95\x00\x00\x00\x01\x00\x00\x00\x00N.", 13)),
              HasSubstr("FRAME of 16777216 bytes runs past the end"));
}

// Protocol 4: memo 1 = a `buffer_bytes` uint8 buffer, 2 = _frombuffer, 3 = dtype('u1'),
// 4 = its shape, 5 = 'C'. `body` follows inside the top-level dict.
std::string ProtocolFourBufferPickle(uint32_t buffer_bytes, const std::string& body) {
  std::string bytes = "\x80\x04}(";
  bytes += 'B';
  for (int i = 0; i < 4; ++i) bytes += static_cast<char>((buffer_bytes >> (8 * i)) & 0xff);
  bytes += std::string(buffer_bytes, 'z');
  bytes += "q\x01\x8c\x12numpy.core.numeric\x8c\x0b_frombuffer\x93q\x02";
  bytes +=
      "\x8c\x05numpy\x8c\x05"
      "dtype\x93\x8c\x02u1\x89\x88\x87Rq\x03";
  bytes += 'J';
  for (int i = 0; i < 4; ++i) bytes += static_cast<char>((buffer_bytes >> (8 * i)) & 0xff);
  bytes +=
      "\x85q\x04\x8c\x01"
      "Cq\x05"
      "00000";  // pop the five, keeping the MARK for SETITEMS
  return bytes + body + "u.";
}

TEST(PickleReader, RejectsOneBufferReusedIntoManyArrays) {
  constexpr uint32_t kBufferBytes = 100000;
  // One array: fine.
  ArrayDict arrays;
  std::string error;
  ASSERT_TRUE(Parse(ProtocolFourBufferPickle(kBufferBytes,
                                             "\x8c\x01"
                                             "ah\x02(h\x01h\x03h\x04h\x05tR"),
                    &arrays, &error))
      << error;
  EXPECT_EQ(arrays.at("a").shape, (std::vector<int64_t>{kBufferBytes}));
  EXPECT_EQ(arrays.at("a").At({7}), 'z');
  // A hundred arrays from the same buffer: a few bytes of input each would cost 100 kB each.
  std::string many;
  for (int k = 0; k < 80; ++k) {
    many += "\x8c\x02" + std::to_string(10 + k) + "h\x02(h\x01h\x03h\x04h\x05tR";
  }
  EXPECT_THAT(RejectionOf(ProtocolFourBufferPickle(kBufferBytes, many)),
              HasSubstr("REDUCE would copy more than"));
  // One array stored under a hundred keys.
  std::string keys =
      "\x8c\x02"
      "10h\x02(h\x01h\x03h\x04h\x05tRq\x06";
  for (int k = 1; k < 80; ++k) keys += "\x8c\x02" + std::to_string(10 + k) + "h\x06";
  EXPECT_THAT(RejectionOf(ProtocolFourBufferPickle(kBufferBytes, keys)),
              HasSubstr("one buffer reused too often) at key"));
}

TEST(PickleReader, RejectsMemoGetOfUnsetIndex) {
  EXPECT_EQ(RejectionOf("(dp0\ng5\n."), "evil.p: byte 5: GET of memo index 5, which was never set");
  EXPECT_THAT(RejectionOf(std::string("\x80\x02}q\x00h\x07.", 7)),
              HasSubstr("byte 5: BINGET of memo index 7, which was never set"));
  EXPECT_THAT(RejectionOf(std::string("\x80\x02j\x00\x00\x00\x01.", 8)),
              HasSubstr("LONG_BINGET of memo index 16777216"));
  EXPECT_THAT(RejectionOf("p0\n."), HasSubstr("byte 0: PUT needs a value but the stack is empty"));
}

TEST(PickleReader, RejectsDeepNesting) {
  EXPECT_THAT(RejectionOf(std::string(101, '(') + "."),
              HasSubstr("byte 100: MARK nests deeper than 100 levels"));
  // Deep nesting without MARKs (TUPLE1 of TUPLE1 ...) is harmless: nothing recurses.
  std::string nested = "\x80\x02N";
  nested += std::string(100000, '\x85');
  nested += ".";
  EXPECT_THAT(RejectionOf(nested), HasSubstr("the pickle holds a tuple"));
}

TEST(PickleReader, RejectsUnknownAndUnsupportedOpcodes) {
  EXPECT_EQ(RejectionOf("(dp0\n\xff"), "evil.p: byte 5: unknown opcode 0xff");
  EXPECT_EQ(RejectionOf("(dp0\nZ"), "evil.p: byte 5: unknown opcode 0x5a ('Z')");
  EXPECT_THAT(RejectionOf("\x80\x02"
                          "cnumpy\nndarray\n)\x81."),
              HasSubstr("byte 18: NEWOBJ is not supported"));
  EXPECT_THAT(RejectionOf("Pabc\n."), HasSubstr("byte 0: PERSID is not supported"));
  EXPECT_THAT(RejectionOf("\x80\x05\x97."), HasSubstr("byte 2: NEXT_BUFFER is not supported"));
  EXPECT_THAT(RejectionOf("\x80\x06N."), HasSubstr("PROTO 6 is not supported"));
}

TEST(PickleReader, RejectsMalformedStructure) {
  EXPECT_THAT(RejectionOf(""), HasSubstr("empty file"));
  EXPECT_THAT(RejectionOf("N"), HasSubstr("byte 1: truncated: the file ends before STOP"));
  EXPECT_THAT(RejectionOf("."), HasSubstr("STOP with 0 values"));
  EXPECT_THAT(RejectionOf("NN."), HasSubstr("STOP with 2 values"));
  EXPECT_THAT(RejectionOf("N."), HasSubstr("the pickle holds a None"));
  EXPECT_THAT(RejectionOf("(Nt0t."), HasSubstr("TUPLE without a preceding MARK"));
  EXPECT_THAT(RejectionOf("(d(N0s."), HasSubstr("SETITEM needs a value but there is none above"));
  EXPECT_THAT(RejectionOf("(dI1\nI2\nI3\nu."), HasSubstr("SETITEMS without a preceding MARK"));
  EXPECT_THAT(RejectionOf("(d(I1\nu."), HasSubstr("odd number of keys"));
  EXPECT_THAT(RejectionOf("(dI1\nI2\ns."), HasSubstr("dict key number 0 is a int"));
  EXPECT_THAT(RejectionOf("S'abc\n."), HasSubstr("STRING argument must be quoted"));
  EXPECT_THAT(RejectionOf("S'\\x4'\n."), HasSubstr("invalid \\x escape"));
  EXPECT_THAT(RejectionOf("I12x\n."), HasSubstr("INT argument '12x' is not a 64-bit"));
  EXPECT_THAT(RejectionOf("I99999999999999999999\n."), HasSubstr("not a 64-bit"));
  EXPECT_THAT(RejectionOf("Fabc\n."), HasSubstr("FLOAT argument 'abc' is not a float"));
  EXPECT_THAT(RejectionOf("c_codecs\nencode\n(V\\u0100\nVlatin1\ntR."), HasSubstr("not latin1"));
}

TEST(PickleReader, ReadPickleFileMessagesStartWithThePath) {
  ArrayDict arrays;
  std::string error;
  const std::string missing = ::testing::TempDir() + "/no_such_file.p";
  EXPECT_FALSE(ReadPickleFile(missing, &arrays, &error));
  EXPECT_THAT(error, StartsWith(missing + ": cannot open"));

  const std::string evil = ::testing::TempDir() + "/evil_reader_test.p";
  {
    std::ofstream file(evil, std::ios::binary);
    file << "cos\nsystem\n(S'ls'\ntR.";
  }
  EXPECT_FALSE(ReadPickleFile(evil, &arrays, &error));
  EXPECT_EQ(error,
            evil + ": byte 0: GLOBAL 'os system' is not allowed (only numpy array globals are)");
  std::remove(evil.c_str());
}

// Truncating a real file anywhere must give an error, never a crash or a partial result.
void ExpectEveryTruncationFails(const std::string& path) {
  const std::vector<uint8_t> bytes = ReadBytes(path);
  ASSERT_GT(bytes.size(), 4096u) << path;
  std::vector<size_t> cuts;
  for (size_t cut = 0; cut < 2048; ++cut) cuts.push_back(cut);
  for (size_t cut = 2048; cut < bytes.size(); cut += 769) cuts.push_back(cut);
  // Around the end, where the second half of the structure lies.
  for (size_t back = 1; back <= 600; ++back) cuts.push_back(bytes.size() - back);
  // Every structural boundary: around each end of line and each opcode-looking byte after one.
  for (size_t i = 0; i < bytes.size(); ++i) {
    if (bytes[i] == '\n') {
      cuts.push_back(i);
      cuts.push_back(i + 1);
      if (i + 2 < bytes.size()) cuts.push_back(i + 2);
    }
  }
  for (size_t cut : cuts) {
    ArrayDict arrays;
    std::string error;
    ASSERT_FALSE(ParsePickle(bytes.data(), cut, "cut.p", &arrays, &error))
        << path << " cut at " << cut;
    ASSERT_THAT(error, StartsWith("cut.p: byte ")) << cut;
    ASSERT_TRUE(arrays.empty()) << cut;
  }
  ArrayDict arrays;
  std::string error;
  EXPECT_TRUE(ParsePickle(bytes.data(), bytes.size(), "whole.p", &arrays, &error)) << error;
}

TEST(PickleReader, TruncationAtAnyOffsetFailsCleanly) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  ExpectEveryTruncationFails(testing::SharedDataPath("ece276a/imuRaw1.p"));
  ExpectEveryTruncationFails(testing::SharedDataPath("pickle_variants/imuRaw1_protocol2.p"));
  ExpectEveryTruncationFails(testing::SharedDataPath("pickle_variants/imuRaw1_protocol4.p"));
  ExpectEveryTruncationFails(testing::SharedDataPath("pickle_variants/imuRaw1_protocol5.p"));
}

TEST(PickleReader, TruncationOfEveryFixtureAtEveryByteFails) {
  for (const char* numpy : {"np1", "np2"}) {
    for (int protocol = 0; protocol <= 5; ++protocol) {
      const std::string name = "mixed_p" + std::to_string(protocol) + "_" + numpy + ".p";
      const std::vector<uint8_t> bytes = ReadBytes(FixturePath(name));
      ASSERT_FALSE(bytes.empty()) << name;
      for (size_t cut = 0; cut < bytes.size(); ++cut) {
        ArrayDict arrays;
        std::string error;
        ASSERT_FALSE(ParsePickle(bytes.data(), cut, name, &arrays, &error)) << name << " " << cut;
      }
    }
  }
}

}  // namespace
}  // namespace orientrack
