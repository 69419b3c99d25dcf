// The restricted unpickler (see io/pickle.h). It interprets the pickle virtual machine over a
// small object model of its own (None, bool, int, float, bytes, str, tuple, list, dict, allowlisted
// globals, numpy dtypes and arrays) and never calls out to anything the file names.
#include <sys/mman.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "io/pickle.h"

namespace orientrack {
namespace {

// Limits that no dict of numpy arrays comes near but that keep hostile input bounded.
constexpr size_t kMaxMarkDepth = 100;      // open MARKs (nesting of tuples/lists/dicts)
constexpr size_t kMaxStackSize = 1 << 20;  // values on the stack
constexpr size_t kMaxMemoSize = 1 << 20;   // memo entries
constexpr size_t kMaxObjects = 1 << 22;    // objects created in one pickle
constexpr int kMaxRank = 32;               // numpy's own limit
constexpr int kHighestProtocol = 5;
constexpr uint64_t kMaxFileBytes = uint64_t{4} << 30;

enum class Kind {
  kNone,
  kBool,
  kInt,
  kFloat,
  kBytes,
  kStr,
  kTuple,
  kList,
  kDict,
  kGlobal,
  kDType,
  kArray
};

const char* KindName(Kind kind) {
  switch (kind) {
    case Kind::kNone:
      return "None";
    case Kind::kBool:
      return "bool";
    case Kind::kInt:
      return "int";
    case Kind::kFloat:
      return "float";
    case Kind::kBytes:
      return "bytes";
    case Kind::kStr:
      return "str";
    case Kind::kTuple:
      return "tuple";
    case Kind::kList:
      return "list";
    case Kind::kDict:
      return "dict";
    case Kind::kGlobal:
      return "global";
    case Kind::kDType:
      return "numpy.dtype";
    case Kind::kArray:
      return "numpy.ndarray";
  }
  return "?";
}

// The only callables a pickle may name.
enum class Callable {
  kReconstruct,
  kNdarrayType,
  kDTypeType,
  kFromBuffer,
  kScalar,
  kCodecsEncode,
  kBytesType
};

struct AllowedGlobal {
  const char* module;
  const char* name;
  Callable callable;
};

constexpr AllowedGlobal kAllowedGlobals[] = {
    {"numpy.core.multiarray", "_reconstruct", Callable::kReconstruct},
    {"numpy._core.multiarray", "_reconstruct", Callable::kReconstruct},
    {"numpy", "ndarray", Callable::kNdarrayType},
    {"numpy", "dtype", Callable::kDTypeType},
    {"numpy.core.numeric", "_frombuffer", Callable::kFromBuffer},
    {"numpy._core.numeric", "_frombuffer", Callable::kFromBuffer},
    {"numpy.core.multiarray", "scalar", Callable::kScalar},
    {"numpy._core.multiarray", "scalar", Callable::kScalar},
    {"_codecs", "encode", Callable::kCodecsEncode},
    // Python 3 writes an empty bytes object as bytes() below protocol 3.
    {"builtins", "bytes", Callable::kBytesType},
    {"__builtin__", "bytes", Callable::kBytesType},
};

struct Object {
  explicit Object(Kind k) : kind(k) {}
  Kind kind;
  bool flag = false;           // kBool value; kDType/kArray: state applied (BUILD done)
  int64_t integer = 0;         // kInt
  double real = 0.0;           // kFloat
  std::string text;            // kBytes: raw bytes; kStr: UTF-8; kGlobal: "module.name"
  std::vector<Object*> items;  // kTuple, kList; kDict as key, value, key, value, ...
  Callable callable = Callable::kReconstruct;  // kGlobal
  DType dtype = DType::kFloat64;               // kDType
  char byte_order = '=';                       // kDType: '<', '>', '|' or '='
  std::unique_ptr<NdArray> array;              // kArray
};

bool HostIsLittleEndian() {
  const uint16_t probe = 1;
  uint8_t first;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

bool DTypeFromName(std::string_view name, DType* dtype) {
  static constexpr std::pair<const char*, DType> kNames[] = {
      {"u1", DType::kUint8},   {"u2", DType::kUint16}, {"i2", DType::kInt16},
      {"i4", DType::kInt32},   {"i8", DType::kInt64},  {"f4", DType::kFloat32},
      {"f8", DType::kFloat64},
  };
  for (const auto& [text, value] : kNames) {
    if (name == text) {
      *dtype = value;
      return true;
    }
  }
  return false;
}

// Printable rendering of bytes taken from the file, for messages.
std::string Printable(std::string_view text, size_t max_length = 60) {
  std::string out;
  for (size_t i = 0; i < text.size(); ++i) {
    if (out.size() >= max_length) {
      out += "...";
      break;
    }
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
    } else {
      static const char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

void AppendUtf8(uint32_t code_point, std::string* out) {
  if (code_point < 0x80) {
    out->push_back(static_cast<char>(code_point));
  } else if (code_point < 0x800) {
    out->push_back(static_cast<char>(0xc0 | (code_point >> 6)));
    out->push_back(static_cast<char>(0x80 | (code_point & 0x3f)));
  } else if (code_point < 0x10000) {
    out->push_back(static_cast<char>(0xe0 | (code_point >> 12)));
    out->push_back(static_cast<char>(0x80 | ((code_point >> 6) & 0x3f)));
    out->push_back(static_cast<char>(0x80 | (code_point & 0x3f)));
  } else {
    out->push_back(static_cast<char>(0xf0 | (code_point >> 18)));
    out->push_back(static_cast<char>(0x80 | ((code_point >> 12) & 0x3f)));
    out->push_back(static_cast<char>(0x80 | ((code_point >> 6) & 0x3f)));
    out->push_back(static_cast<char>(0x80 | (code_point & 0x3f)));
  }
}

// str.encode('latin1') of a UTF-8 string: every code point must be below 256.
bool Utf8ToLatin1(std::string_view utf8, std::string* latin1, std::string* why) {
  latin1->clear();
  latin1->reserve(utf8.size());
  for (size_t i = 0; i < utf8.size();) {
    const unsigned char c = static_cast<unsigned char>(utf8[i]);
    if (c < 0x80) {
      latin1->push_back(static_cast<char>(c));
      ++i;
    } else if ((c & 0xe0) == 0xc0 && i + 1 < utf8.size() &&
               (static_cast<unsigned char>(utf8[i + 1]) & 0xc0) == 0x80) {
      const uint32_t code_point =
          ((c & 0x1fu) << 6) | (static_cast<unsigned char>(utf8[i + 1]) & 0x3fu);
      if (code_point < 0x80) {
        *why = "overlong UTF-8 at string offset " + std::to_string(i);
        return false;
      }
      if (code_point > 0xff) {
        *why = "the character at string offset " + std::to_string(i) +
               " is not latin1 (only code points below 256 are bytes)";
        return false;
      }
      latin1->push_back(static_cast<char>(code_point));
      i += 2;
    } else {
      *why = "the character at string offset " + std::to_string(i) +
             " is not latin1 (only code points below 256 are bytes)";
      return false;
    }
  }
  return true;
}

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// codecs.escape_decode, Python's decoding of a STRING argument: \\ \' \" \a \b \f \n \r \t
// \v, \xNN, octal \NNN; unknown escapes stay as they are.
// `out` needs line.size() bytes: the decoded text is never longer.
bool DecodeEscapes(std::string_view line, char* out, size_t* length, std::string* problem) {
  const char* p = line.data();
  const char* const end = line.data() + line.size();
  size_t n = 0;
  auto put = [&](char c) { out[n++] = c; };
  while (p < end) {
    if (*p != '\\') {
      put(*p++);
      continue;
    }
    if (p + 1 >= end) {
      *problem = "argument ends with a lone backslash";
      return false;
    }
    const char c = p[1];
    p += 2;
    switch (c) {
      case '\\':
        put('\\');
        break;
      case '\'':
        put('\'');
        break;
      case '"':
        put('"');
        break;
      case 'a':
        put('\a');
        break;
      case 'b':
        put('\b');
        break;
      case 'f':
        put('\f');
        break;
      case 'n':
        put('\n');
        break;
      case 'r':
        put('\r');
        break;
      case 't':
        put('\t');
        break;
      case 'v':
        put('\v');
        break;
      case 'x': {
        const int high = p < end ? HexDigit(p[0]) : -1;
        const int low = p + 1 < end ? HexDigit(p[1]) : -1;
        if (high < 0 || low < 0) {
          *problem = "invalid \\x escape at string offset " + std::to_string(p - 2 - line.data());
          return false;
        }
        put(static_cast<char>(high * 16 + low));
        p += 2;
        break;
      }
      default:
        if (c >= '0' && c <= '7') {
          int value = c - '0';
          for (int digits = 1; digits < 3 && p < end && *p >= '0' && *p <= '7'; ++digits, ++p) {
            value = value * 8 + (*p - '0');
          }
          put(static_cast<char>(value & 0xff));
        } else {
          put('\\');
          put(c);
        }
    }
  }
  *length = n;
  return true;
}

bool ParseDecimal(std::string_view text, int64_t* value) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return false;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), *value);
  return result.ec == std::errc() && result.ptr == text.data() + text.size();
}

uint64_t LoadLittleEndian(const uint8_t* bytes, int count) {
  uint64_t value = 0;
  for (int i = count; i-- > 0;) value = (value << 8) | bytes[i];
  return value;
}

class Unpickler {
 public:
  Unpickler(const uint8_t* data, size_t size, const std::string& name)
      : data_(data), size_(size), name_(name) {}

  bool Run(ArrayDict* arrays, std::string* error);

 private:
  // Sets error_ to "<name>: byte <opcode offset>: <message>" and returns false.
  bool Fail(const std::string& message);
  bool FailHere(const std::string& message) { return Fail(std::string(op_name_) + " " + message); }

  Object* New(Kind kind);
  bool Push(Object* object);
  bool Pop(Object** object);
  bool Top(Object** object);
  bool PopToMark(std::vector<Object*>* items);

  // Argument readers; each checks the bytes are present.
  bool ReadBytes(size_t count, const uint8_t** bytes);
  bool ReadUnsigned(int count, uint64_t* value);
  bool ReadLine(std::string_view* line);
  bool ReadCountedBytes(uint64_t count, Kind kind);

  bool DoOpcode(uint8_t opcode);
  bool DoString(std::string_view line);
  bool DoUnicode(std::string_view line);
  bool DoLong(const uint8_t* bytes, size_t count);
  bool DoGlobal(std::string_view module, std::string_view name);
  bool DoMemoGet(uint64_t index);
  bool DoMemoPut(uint64_t index);
  bool DoSetItems(Object* dict, const std::vector<Object*>& items);
  bool DoReduce();
  bool DoBuild();

  bool ReduceReconstruct(const std::vector<Object*>& args);
  bool ReduceDType(const std::vector<Object*>& args);
  bool ReduceFromBuffer(const std::vector<Object*>& args);
  bool ReduceScalar(const std::vector<Object*>& args);
  bool ReduceCodecsEncode(const std::vector<Object*>& args);
  bool BuildArray(Object* array, Object* state);
  bool BuildDType(Object* dtype, Object* state);

  bool ShapeFromTuple(const Object* tuple, std::vector<int64_t>* shape, const char* what);
  bool MakeArray(const Object* dtype, std::vector<int64_t> shape, bool fortran_order,
                 const std::string& data, NdArray* array, const char* what);
  bool Finish(Object* result, ArrayDict* arrays);
  // Counts bytes copied out of objects already built (arrays, re-encoded strings). A memo GET can
  // reuse one large buffer many times for a few bytes of input, so the total is capped at a
  // multiple of the input size.
  bool Charge(uint64_t bytes);

  const uint8_t* data_;
  size_t size_;
  const std::string& name_;
  size_t pos_ = 0;
  size_t op_offset_ = 0;
  const char* op_name_ = "";
  std::string error_;
  bool stopped_ = false;
  Object* result_ = nullptr;

  std::vector<std::unique_ptr<Object>> objects_;  // owns everything; references may form cycles
  std::vector<Object*> stack_;
  std::vector<size_t> marks_;  // stack_ sizes at each open MARK
  std::unordered_map<uint64_t, Object*> memo_;
  uint64_t derived_bytes_ = 0;
};

// Opcode names as pickletools prints them (for messages).
const char* OpcodeName(uint8_t opcode) {
  switch (opcode) {
    case '(':
      return "MARK";
    case '.':
      return "STOP";
    case '0':
      return "POP";
    case '1':
      return "POP_MARK";
    case '2':
      return "DUP";
    case 'F':
      return "FLOAT";
    case 'I':
      return "INT";
    case 'J':
      return "BININT";
    case 'K':
      return "BININT1";
    case 'L':
      return "LONG";
    case 'M':
      return "BININT2";
    case 'N':
      return "NONE";
    case 'P':
      return "PERSID";
    case 'Q':
      return "BINPERSID";
    case 'R':
      return "REDUCE";
    case 'S':
      return "STRING";
    case 'T':
      return "BINSTRING";
    case 'U':
      return "SHORT_BINSTRING";
    case 'V':
      return "UNICODE";
    case 'X':
      return "BINUNICODE";
    case 'a':
      return "APPEND";
    case 'b':
      return "BUILD";
    case 'c':
      return "GLOBAL";
    case 'd':
      return "DICT";
    case '}':
      return "EMPTY_DICT";
    case 'e':
      return "APPENDS";
    case 'g':
      return "GET";
    case 'h':
      return "BINGET";
    case 'i':
      return "INST";
    case 'j':
      return "LONG_BINGET";
    case 'l':
      return "LIST";
    case ']':
      return "EMPTY_LIST";
    case 'o':
      return "OBJ";
    case 'p':
      return "PUT";
    case 'q':
      return "BINPUT";
    case 'r':
      return "LONG_BINPUT";
    case 's':
      return "SETITEM";
    case 't':
      return "TUPLE";
    case ')':
      return "EMPTY_TUPLE";
    case 'u':
      return "SETITEMS";
    case 'G':
      return "BINFLOAT";
    case 'B':
      return "BINBYTES";
    case 'C':
      return "SHORT_BINBYTES";
    case 0x80:
      return "PROTO";
    case 0x81:
      return "NEWOBJ";
    case 0x82:
      return "EXT1";
    case 0x83:
      return "EXT2";
    case 0x84:
      return "EXT4";
    case 0x85:
      return "TUPLE1";
    case 0x86:
      return "TUPLE2";
    case 0x87:
      return "TUPLE3";
    case 0x88:
      return "NEWTRUE";
    case 0x89:
      return "NEWFALSE";
    case 0x8a:
      return "LONG1";
    case 0x8b:
      return "LONG4";
    case 0x8c:
      return "SHORT_BINUNICODE";
    case 0x8d:
      return "BINUNICODE8";
    case 0x8e:
      return "BINBYTES8";
    case 0x8f:
      return "EMPTY_SET";
    case 0x90:
      return "ADDITEMS";
    case 0x91:
      return "FROZENSET";
    case 0x92:
      return "NEWOBJ_EX";
    case 0x93:
      return "STACK_GLOBAL";
    case 0x94:
      return "MEMOIZE";
    case 0x95:
      return "FRAME";
    case 0x96:
      return "BYTEARRAY8";
    case 0x97:
      return "NEXT_BUFFER";
    case 0x98:
      return "READONLY_BUFFER";
    default:
      return nullptr;
  }
}

bool Unpickler::Charge(uint64_t bytes) {
  // Every legitimate layout copies its data at most twice (Python 3's latin1 strings, then the
  // array), so four times the input leaves room.
  const uint64_t budget = 4 * static_cast<uint64_t>(size_) + (uint64_t{1} << 20);
  derived_bytes_ += bytes;
  if (derived_bytes_ > budget) {
    return FailHere("would copy more than " + std::to_string(budget) + " bytes out of a " +
                    std::to_string(size_) + "-byte pickle (one buffer reused too often)");
  }
  return true;
}

bool Unpickler::Fail(const std::string& message) {
  error_ = name_ + ": byte " + std::to_string(op_offset_) + ": " + message;
  return false;
}

Object* Unpickler::New(Kind kind) {
  if (objects_.size() >= kMaxObjects) {
    Fail(std::string(op_name_) + ": more than " + std::to_string(kMaxObjects) +
         " objects in one pickle");
    return nullptr;
  }
  objects_.push_back(std::make_unique<Object>(kind));
  return objects_.back().get();
}

bool Unpickler::Push(Object* object) {
  if (object == nullptr) return false;  // New() failed and set the error
  if (stack_.size() >= kMaxStackSize) {
    return FailHere("overflows the stack (more than " + std::to_string(kMaxStackSize) + " values)");
  }
  stack_.push_back(object);
  return true;
}

bool Unpickler::Pop(Object** object) {
  const size_t base = marks_.empty() ? 0 : marks_.back();
  if (stack_.size() <= base) {
    return FailHere(marks_.empty() ? "needs a value but the stack is empty"
                                   : "needs a value but there is none above the last MARK");
  }
  *object = stack_.back();
  stack_.pop_back();
  return true;
}

bool Unpickler::Top(Object** object) {
  const size_t base = marks_.empty() ? 0 : marks_.back();
  if (stack_.size() <= base) {
    return FailHere(marks_.empty() ? "needs a value but the stack is empty"
                                   : "needs a value but there is none above the last MARK");
  }
  *object = stack_.back();
  return true;
}

bool Unpickler::PopToMark(std::vector<Object*>* items) {
  if (marks_.empty()) return FailHere("without a preceding MARK");
  const size_t mark = marks_.back();
  marks_.pop_back();
  items->assign(stack_.begin() + static_cast<std::ptrdiff_t>(mark), stack_.end());
  stack_.resize(mark);
  return true;
}

bool Unpickler::ReadBytes(size_t count, const uint8_t** bytes) {
  if (count > size_ - pos_) {
    return FailHere("argument truncated: needs " + std::to_string(count) + " bytes, " +
                    std::to_string(size_ - pos_) + " left in the file");
  }
  *bytes = data_ + pos_;
  pos_ += count;
  return true;
}

bool Unpickler::ReadUnsigned(int count, uint64_t* value) {
  const uint8_t* bytes;
  if (!ReadBytes(static_cast<size_t>(count), &bytes)) return false;
  *value = LoadLittleEndian(bytes, count);
  return true;
}

bool Unpickler::ReadLine(std::string_view* line) {
  const void* newline = std::memchr(data_ + pos_, '\n', size_ - pos_);
  if (newline == nullptr) return FailHere("argument truncated: no end of line before end of file");
  const size_t end = static_cast<size_t>(static_cast<const uint8_t*>(newline) - data_);
  *line = std::string_view(reinterpret_cast<const char*>(data_ + pos_), end - pos_);
  pos_ = end + 1;
  return true;
}

bool Unpickler::ReadCountedBytes(uint64_t count, Kind kind) {
  const uint8_t* bytes;
  if (count > size_ - pos_) {
    return FailHere("declares " + std::to_string(count) + " bytes but " +
                    std::to_string(size_ - pos_) + " are left in the file");
  }
  if (!ReadBytes(static_cast<size_t>(count), &bytes)) return false;
  Object* object = New(kind);
  if (object == nullptr) return false;
  object->text.assign(reinterpret_cast<const char*>(bytes), static_cast<size_t>(count));
  return Push(object);
}

// STRING: a Python 2 repr, quoted with ' or ", decoded like codecs.escape_decode.
bool Unpickler::DoString(std::string_view line) {
  if (line.size() < 2 || line.front() != line.back() ||
      (line.front() != '\'' && line.front() != '"')) {
    return FailHere("argument must be quoted, got '" + Printable(line) + "'");
  }
  line = line.substr(1, line.size() - 2);
  Object* object = New(Kind::kBytes);
  if (object == nullptr) return false;
  // One pass into a buffer of the input's size (measuring first costs more than it saves).
  size_t length = 0;
  std::string problem;
  object->text.resize(line.size());
  if (!DecodeEscapes(line, object->text.data(), &length, &problem)) return FailHere(problem);
  object->text.resize(length);
  return Push(object);
}

// UNICODE: raw-unicode-escape (bytes are latin1 code points; \uXXXX and \UXXXXXXXX escapes).
bool Unpickler::DoUnicode(std::string_view line) {
  Object* object = New(Kind::kStr);
  if (object == nullptr) return false;
  std::string& out = object->text;
  out.reserve(line.size());
  for (size_t i = 0; i < line.size();) {
    const unsigned char c = static_cast<unsigned char>(line[i]);
    if (c == '\\') {
      // An escape needs an odd run of backslashes before the 'u'.
      size_t run = 0;
      while (i + run < line.size() && line[i + run] == '\\') ++run;
      const size_t after = i + run;
      if (run % 2 == 1 && after < line.size() && (line[after] == 'u' || line[after] == 'U')) {
        for (size_t k = 0; k + 1 < run; ++k) out += '\\';
        const size_t digits = line[after] == 'u' ? 4 : 8;
        if (after + 1 + digits > line.size()) {
          return FailHere("truncated \\" + std::string(1, line[after]) + " escape at offset " +
                          std::to_string(after - 1));
        }
        uint32_t code_point = 0;
        for (size_t k = 0; k < digits; ++k) {
          const int nibble = HexDigit(line[after + 1 + k]);
          if (nibble < 0) {
            return FailHere("invalid \\u escape at offset " + std::to_string(after - 1));
          }
          code_point = code_point * 16 + static_cast<uint32_t>(nibble);
        }
        if (code_point > 0x10ffff) {
          return FailHere("\\U escape beyond U+10FFFF at offset " + std::to_string(after - 1));
        }
        AppendUtf8(code_point, &out);
        i = after + 1 + digits;
      } else {
        out.append(run, '\\');
        i = after;
      }
    } else {
      AppendUtf8(c, &out);
      ++i;
    }
  }
  return Push(object);
}

// LONG1/LONG4: little-endian two's complement.
bool Unpickler::DoLong(const uint8_t* bytes, size_t count) {
  Object* object = New(Kind::kInt);
  if (object == nullptr) return false;
  if (count > 8) {
    // Wider encodings are accepted when they are only sign extension.
    const uint8_t fill = (bytes[count - 1] & 0x80) ? 0xff : 0x00;
    for (size_t i = 8; i < count; ++i) {
      if (bytes[i] != fill)
        return FailHere("integer of " + std::to_string(count) + " bytes does not fit 64 bits");
    }
    if ((bytes[7] & 0x80) != (fill & 0x80)) {
      return FailHere("integer of " + std::to_string(count) + " bytes does not fit 64 bits");
    }
    count = 8;
  }
  uint64_t value = count == 0 ? 0 : LoadLittleEndian(bytes, static_cast<int>(count));
  if (count > 0 && count < 8 && (bytes[count - 1] & 0x80)) {
    value |= ~uint64_t{0} << (8 * count);  // sign extend
  }
  object->integer = static_cast<int64_t>(value);
  return Push(object);
}

bool Unpickler::DoGlobal(std::string_view module, std::string_view name) {
  for (const AllowedGlobal& allowed : kAllowedGlobals) {
    if (module == allowed.module && name == allowed.name) {
      Object* object = New(Kind::kGlobal);
      if (object == nullptr) return false;
      object->callable = allowed.callable;
      object->text = std::string(module) + "." + std::string(name);
      return Push(object);
    }
  }
  return FailHere("'" + Printable(module) + " " + Printable(name) +
                  "' is not allowed (only numpy array globals are)");
}

bool Unpickler::DoMemoGet(uint64_t index) {
  const auto found = memo_.find(index);
  if (found == memo_.end()) {
    return FailHere("of memo index " + std::to_string(index) + ", which was never set");
  }
  return Push(found->second);
}

bool Unpickler::DoMemoPut(uint64_t index) {
  Object* top;
  if (!Top(&top)) return false;
  if (memo_.size() >= kMaxMemoSize && memo_.count(index) == 0) {
    return FailHere("overflows the memo (more than " + std::to_string(kMaxMemoSize) + " entries)");
  }
  memo_[index] = top;
  return true;
}

bool Unpickler::DoSetItems(Object* dict, const std::vector<Object*>& items) {
  if (dict->kind != Kind::kDict) {
    return FailHere("on a " + std::string(KindName(dict->kind)) + ", expected a dict");
  }
  if (items.size() % 2 != 0) return FailHere("with an odd number of keys and values");
  dict->items.insert(dict->items.end(), items.begin(), items.end());
  return true;
}

// "(str, bool, bool)" for messages about argument shapes.
std::string DescribeTuple(const std::vector<Object*>& items) {
  std::string text = "(";
  for (size_t i = 0; i < items.size(); ++i) {
    if (i > 0) text += ", ";
    if (i >= 8) {
      text += "...";
      break;
    }
    text += KindName(items[i]->kind);
  }
  return text + ")";
}

bool IsText(const Object* object) {
  return object->kind == Kind::kBytes || object->kind == Kind::kStr;
}
bool IsIntegral(const Object* object) {
  return object->kind == Kind::kInt || object->kind == Kind::kBool;
}
int64_t IntegralValue(const Object* object) {
  return object->kind == Kind::kBool ? (object->flag ? 1 : 0) : object->integer;
}

bool Unpickler::DoReduce() {
  Object* args;
  Object* callable;
  if (!Pop(&args) || !Pop(&callable)) return false;
  if (callable->kind != Kind::kGlobal) {
    return FailHere("of a " + std::string(KindName(callable->kind)) +
                    ": only allowlisted numpy callables may be called");
  }
  if (args->kind != Kind::kTuple) {
    return FailHere("of " + callable->text + " with a " + KindName(args->kind) +
                    " of arguments, expected a tuple");
  }
  const std::vector<Object*>& items = args->items;
  switch (callable->callable) {
    case Callable::kReconstruct:
      return ReduceReconstruct(items);
    case Callable::kDTypeType:
      return ReduceDType(items);
    case Callable::kFromBuffer:
      return ReduceFromBuffer(items);
    case Callable::kScalar:
      return ReduceScalar(items);
    case Callable::kCodecsEncode:
      return ReduceCodecsEncode(items);
    case Callable::kBytesType:
      if (!items.empty()) {
        return FailHere("of " + callable->text + ": expected no arguments, got " +
                        DescribeTuple(items));
      }
      return Push(New(Kind::kBytes));
    case Callable::kNdarrayType:
      return FailHere("of " + callable->text +
                      " is not allowed (arrays come from _reconstruct or _frombuffer)");
  }
  return FailHere("of an unknown callable");
}

// _reconstruct(numpy.ndarray, (0,), b'b'): an empty array that BUILD fills in.
bool Unpickler::ReduceReconstruct(const std::vector<Object*>& args) {
  if (args.size() != 3 || args[0]->kind != Kind::kGlobal ||
      args[0]->callable != Callable::kNdarrayType || args[1]->kind != Kind::kTuple ||
      !IsText(args[2])) {
    return FailHere(
        "of numpy _reconstruct: expected arguments (numpy.ndarray, tuple, bytes), got " +
        DescribeTuple(args));
  }
  Object* array = New(Kind::kArray);
  if (array == nullptr) return false;
  array->array = std::make_unique<NdArray>();
  return Push(array);
}

// numpy.dtype('f8', False, True): the type; BUILD then sets its byte order.
bool Unpickler::ReduceDType(const std::vector<Object*>& args) {
  if (args.size() != 3 || !IsText(args[0]) || !IsIntegral(args[1]) || !IsIntegral(args[2])) {
    return FailHere("of numpy.dtype: expected arguments (str, bool, bool), got " +
                    DescribeTuple(args));
  }
  DType dtype;
  if (!DTypeFromName(args[0]->text, &dtype)) {
    return FailHere("of numpy.dtype: dtype '" + Printable(args[0]->text) +
                    "' is not supported (only u1 u2 i2 i4 i8 f4 f8 are)");
  }
  Object* object = New(Kind::kDType);
  if (object == nullptr) return false;
  object->dtype = dtype;
  object->byte_order = '=';
  return Push(object);
}

bool Unpickler::ShapeFromTuple(const Object* tuple, std::vector<int64_t>* shape, const char* what) {
  if (tuple->kind != Kind::kTuple) {
    return FailHere(std::string(what) + ": shape is a " + KindName(tuple->kind) +
                    ", expected a tuple of ints");
  }
  if (tuple->items.size() > static_cast<size_t>(kMaxRank)) {
    return FailHere(std::string(what) + ": shape has " + std::to_string(tuple->items.size()) +
                    " dimensions (at most " + std::to_string(kMaxRank) + ")");
  }
  shape->clear();
  for (const Object* extent : tuple->items) {
    if (!IsIntegral(extent) || IntegralValue(extent) < 0) {
      return FailHere(std::string(what) + ": shape " + DescribeTuple(tuple->items) +
                      " must hold non-negative ints");
    }
    shape->push_back(IntegralValue(extent));
  }
  return true;
}

bool Unpickler::MakeArray(const Object* dtype, std::vector<int64_t> shape, bool fortran_order,
                          const std::string& data, NdArray* array, const char* what) {
  const uint64_t item_size = static_cast<uint64_t>(DTypeSize(dtype->dtype));
  uint64_t count = 1;
  std::string shape_text = "(";
  for (size_t d = 0; d < shape.size(); ++d) {
    shape_text += (d > 0 ? ", " : "") + std::to_string(shape[d]);
  }
  shape_text += shape.size() == 1 ? ",)" : ")";
  bool overflow = false;
  const bool empty = std::find(shape.begin(), shape.end(), 0) != shape.end();
  if (empty) count = 0;
  for (size_t d = 0; d < shape.size() && !empty && !overflow; ++d) {
    const uint64_t extent = static_cast<uint64_t>(shape[d]);
    if (count > static_cast<uint64_t>(std::numeric_limits<int64_t>::max()) / extent) {
      overflow = true;
    } else {
      count *= extent;
    }
  }
  if (overflow || count > static_cast<uint64_t>(std::numeric_limits<int64_t>::max()) / item_size) {
    return FailHere(std::string(what) + ": shape " + shape_text + " of " + DTypeName(dtype->dtype) +
                    " overflows 64-bit sizes");
  }
  const uint64_t needed = count * item_size;
  if (needed != data.size()) {
    return FailHere(std::string(what) + ": shape " + shape_text + " of " + DTypeName(dtype->dtype) +
                    " needs " + std::to_string(needed) + " bytes but the data holds " +
                    std::to_string(data.size()));
  }
  if (!Charge(needed)) return false;
  array->dtype = dtype->dtype;
  array->shape = std::move(shape);
  array->fortran_order = fortran_order;
  array->bytes.assign(data.begin(), data.end());
  const bool host_little = HostIsLittleEndian();
  const bool swap = item_size > 1 && ((dtype->byte_order == '<' && !host_little) ||
                                      (dtype->byte_order == '>' && host_little));
  if (swap) {
    uint8_t* bytes = array->bytes.data();
    for (uint64_t i = 0; i < needed; i += item_size) {
      for (uint64_t a = 0, b = item_size - 1; a < b; ++a, --b)
        std::swap(bytes[i + a], bytes[i + b]);
    }
  }
  return true;
}

// _frombuffer(buffer, dtype, shape, order): a whole array in one call (protocol 5).
bool Unpickler::ReduceFromBuffer(const std::vector<Object*>& args) {
  if (args.size() != 4 || args[0]->kind != Kind::kBytes || args[1]->kind != Kind::kDType ||
      args[2]->kind != Kind::kTuple || !IsText(args[3])) {
    return FailHere(
        "of numpy _frombuffer: expected arguments (bytes, numpy.dtype, tuple, str), got " +
        DescribeTuple(args));
  }
  const std::string& order = args[3]->text;
  if (order != "C" && order != "F") {
    return FailHere("of numpy _frombuffer: order '" + Printable(order) + "', expected 'C' or 'F'");
  }
  std::vector<int64_t> shape;
  if (!ShapeFromTuple(args[2], &shape, "of numpy _frombuffer")) return false;
  Object* array = New(Kind::kArray);
  if (array == nullptr) return false;
  array->array = std::make_unique<NdArray>();
  if (!MakeArray(args[1], std::move(shape), order == "F", args[0]->text, array->array.get(),
                 "of numpy _frombuffer")) {
    return false;
  }
  array->flag = true;
  return Push(array);
}

// scalar(dtype, bytes): a numpy scalar such as numpy.float64(1.5), kept as a 0-d array.
bool Unpickler::ReduceScalar(const std::vector<Object*>& args) {
  if (args.size() != 2 || args[0]->kind != Kind::kDType || args[1]->kind != Kind::kBytes) {
    return FailHere("of numpy scalar: expected arguments (numpy.dtype, bytes), got " +
                    DescribeTuple(args));
  }
  Object* array = New(Kind::kArray);
  if (array == nullptr) return false;
  array->array = std::make_unique<NdArray>();
  if (!MakeArray(args[0], {}, false, args[1]->text, array->array.get(), "of numpy scalar")) {
    return false;
  }
  array->flag = true;
  return Push(array);
}

// _codecs.encode(str, 'latin1'): how Python 3 writes bytes below protocol 3.
bool Unpickler::ReduceCodecsEncode(const std::vector<Object*>& args) {
  if (args.size() != 2 || args[0]->kind != Kind::kStr || args[1]->kind != Kind::kStr) {
    return FailHere("of _codecs.encode: expected arguments (str, 'latin1'), got " +
                    DescribeTuple(args));
  }
  const std::string& encoding = args[1]->text;
  if (encoding != "latin1" && encoding != "latin-1" && encoding != "iso-8859-1") {
    return FailHere("of _codecs.encode: encoding '" + Printable(encoding) +
                    "' is not supported (only latin1 is)");
  }
  if (!Charge(args[0]->text.size())) return false;
  Object* bytes = New(Kind::kBytes);
  if (bytes == nullptr) return false;
  std::string why;
  if (!Utf8ToLatin1(args[0]->text, &bytes->text, &why)) {
    return FailHere("of _codecs.encode: " + why);
  }
  return Push(bytes);
}

bool Unpickler::DoBuild() {
  Object* state;
  Object* target;
  if (!Pop(&state) || !Top(&target)) return false;
  if (target->kind == Kind::kArray) return BuildArray(target, state);
  if (target->kind == Kind::kDType) return BuildDType(target, state);
  return FailHere("of a " + std::string(KindName(target->kind)) +
                  " is not supported (only numpy arrays and dtypes take a state)");
}

// ndarray state: (version, shape, dtype, is_fortran, data), or the older form without version.
bool Unpickler::BuildArray(Object* array, Object* state) {
  if (array->flag) return FailHere("of an array that already has its state");
  const std::vector<Object*>* items = state->kind == Kind::kTuple ? &state->items : nullptr;
  if (items == nullptr || (items->size() != 5 && items->size() != 4)) {
    return FailHere(
        "of numpy.ndarray: expected state (int, tuple, numpy.dtype, bool, bytes), got " +
        (items ? DescribeTuple(*items) : std::string("a ") + KindName(state->kind)));
  }
  const size_t first = items->size() - 4;
  if (first == 1 && (!IsIntegral((*items)[0]) || IntegralValue((*items)[0]) != 1)) {
    return FailHere("of numpy.ndarray: state version is not 1");
  }
  const Object* shape_object = (*items)[first];
  const Object* dtype = (*items)[first + 1];
  const Object* fortran = (*items)[first + 2];
  const Object* data = (*items)[first + 3];
  if (shape_object->kind != Kind::kTuple || dtype->kind != Kind::kDType || !IsIntegral(fortran) ||
      data->kind != Kind::kBytes) {
    return FailHere(
        "of numpy.ndarray: expected state (int, tuple, numpy.dtype, bool, bytes), got " +
        DescribeTuple(*items));
  }
  std::vector<int64_t> shape;
  if (!ShapeFromTuple(shape_object, &shape, "of numpy.ndarray")) return false;
  if (!MakeArray(dtype, std::move(shape), IntegralValue(fortran) != 0, data->text,
                 array->array.get(), "of numpy.ndarray")) {
    return false;
  }
  array->flag = true;
  return true;
}

// dtype state: (3, '<', None, None, None, -1, -1, 0) (version 4 adds metadata).
bool Unpickler::BuildDType(Object* dtype, Object* state) {
  if (dtype->flag) return FailHere("of a dtype that already has its state");
  const std::vector<Object*>* items = state->kind == Kind::kTuple ? &state->items : nullptr;
  if (items == nullptr || (items->size() != 8 && items->size() != 9) || !IsIntegral((*items)[0]) ||
      !IsText((*items)[1])) {
    return FailHere("of numpy.dtype: expected state (3, '<', None, None, None, -1, -1, 0), got " +
                    (items ? DescribeTuple(*items) : std::string("a ") + KindName(state->kind)));
  }
  const int64_t version = IntegralValue((*items)[0]);
  if (version != 3 && version != 4) {
    return FailHere("of numpy.dtype: state version " + std::to_string(version) +
                    " is not supported (3 and 4 are)");
  }
  const std::string& order = (*items)[1]->text;
  if (order.size() != 1 || std::strchr("<>|=", order[0]) == nullptr) {
    return FailHere("of numpy.dtype: byte order '" + Printable(order) + "', expected < > | or =");
  }
  for (size_t i = 2; i <= 4; ++i) {
    if ((*items)[i]->kind != Kind::kNone) {
      return FailHere("of numpy.dtype: structured and sub-array dtypes are not supported");
    }
  }
  for (size_t i = 5; i <= 7; ++i) {
    if (!IsIntegral((*items)[i])) {
      return FailHere("of numpy.dtype: expected ints for elsize, alignment and flags, got " +
                      DescribeTuple(*items));
    }
  }
  dtype->byte_order = order[0];
  dtype->flag = true;
  return true;
}

bool Unpickler::DoOpcode(uint8_t opcode) {
  std::string_view line;
  const uint8_t* bytes;
  uint64_t count;
  Object* object;
  std::vector<Object*> items;
  switch (opcode) {
    case 0x80: {  // PROTO
      if (!ReadUnsigned(1, &count)) return false;
      if (count > static_cast<uint64_t>(kHighestProtocol)) {
        return FailHere(std::to_string(count) + " is not supported (protocols 0 to 5 are)");
      }
      return true;
    }
    case 0x95:  // FRAME: framing only groups opcodes; check it fits and read on.
      if (!ReadUnsigned(8, &count)) return false;
      if (count > size_ - pos_) {
        return FailHere("of " + std::to_string(count) + " bytes runs past the end of the file (" +
                        std::to_string(size_ - pos_) + " bytes left)");
      }
      return true;
    case '.':  // STOP
      if (marks_.empty() && stack_.size() == 1) {
        result_ = stack_.back();
        stopped_ = true;
        return true;
      }
      return FailHere("with " + std::to_string(stack_.size()) + " values on the stack and " +
                      std::to_string(marks_.size()) + " open MARKs, expected exactly one value");
    case '(':  // MARK
      if (marks_.size() >= kMaxMarkDepth) {
        return FailHere("nests deeper than " + std::to_string(kMaxMarkDepth) + " levels");
      }
      marks_.push_back(stack_.size());
      return true;
    case '0':  // POP (of a value, or of an empty MARK as Python does)
      if (!marks_.empty() && stack_.size() == marks_.back()) {
        marks_.pop_back();
        return true;
      }
      return Pop(&object);
    case '1':  // POP_MARK
      return PopToMark(&items);
    case '2':  // DUP
      if (!Top(&object)) return false;
      return Push(object);

    case 'N':
      return Push(New(Kind::kNone));
    case 0x88:
    case 0x89:
      object = New(Kind::kBool);
      if (object == nullptr) return false;
      object->flag = opcode == 0x88;
      return Push(object);
    case 'I':
    case 'L': {
      if (!ReadLine(&line)) return false;
      if (opcode == 'I' && (line == "00" || line == "01")) {
        object = New(Kind::kBool);
        if (object == nullptr) return false;
        object->flag = line == "01";
        return Push(object);
      }
      if (opcode == 'L' && !line.empty() && line.back() == 'L') line.remove_suffix(1);
      int64_t value;
      if (!ParseDecimal(line, &value)) {
        return FailHere("argument '" + Printable(line) + "' is not a 64-bit decimal integer");
      }
      object = New(Kind::kInt);
      if (object == nullptr) return false;
      object->integer = value;
      return Push(object);
    }
    case 'J':
    case 'K':
    case 'M': {
      const int width = opcode == 'J' ? 4 : opcode == 'K' ? 1 : 2;
      if (!ReadUnsigned(width, &count)) return false;
      object = New(Kind::kInt);
      if (object == nullptr) return false;
      object->integer = opcode == 'J' ? static_cast<int64_t>(static_cast<int32_t>(count))
                                      : static_cast<int64_t>(count);
      return Push(object);
    }
    case 0x8a:  // LONG1
      if (!ReadUnsigned(1, &count) || !ReadBytes(static_cast<size_t>(count), &bytes)) return false;
      return DoLong(bytes, static_cast<size_t>(count));
    case 0x8b:  // LONG4
      if (!ReadUnsigned(4, &count)) return false;
      if (count > 0x7fffffff) return FailHere("has a negative byte count");
      if (!ReadBytes(static_cast<size_t>(count), &bytes)) return false;
      return DoLong(bytes, static_cast<size_t>(count));
    case 'F': {
      if (!ReadLine(&line)) return false;
      double value = 0.0;
      const auto result = std::from_chars(line.data(), line.data() + line.size(), value);
      if (result.ec != std::errc() || result.ptr != line.data() + line.size()) {
        return FailHere("argument '" + Printable(line) + "' is not a float");
      }
      object = New(Kind::kFloat);
      if (object == nullptr) return false;
      object->real = value;
      return Push(object);
    }
    case 'G': {
      if (!ReadBytes(8, &bytes)) return false;
      uint64_t bits = 0;
      for (int i = 0; i < 8; ++i) bits = (bits << 8) | bytes[i];  // big-endian
      object = New(Kind::kFloat);
      if (object == nullptr) return false;
      std::memcpy(&object->real, &bits, sizeof(bits));
      return Push(object);
    }

    case 'S':
      if (!ReadLine(&line)) return false;
      return DoString(line);
    case 'V':
      if (!ReadLine(&line)) return false;
      return DoUnicode(line);
    case 'T':  // BINSTRING: signed 4-byte length
      if (!ReadUnsigned(4, &count)) return false;
      if (count > 0x7fffffff) return FailHere("has a negative length");
      return ReadCountedBytes(count, Kind::kBytes);
    case 'U':
    case 'C':
      if (!ReadUnsigned(1, &count)) return false;
      return ReadCountedBytes(count, Kind::kBytes);
    case 'B':
      if (!ReadUnsigned(4, &count)) return false;
      return ReadCountedBytes(count, Kind::kBytes);
    case 0x8e:  // BINBYTES8
    case 0x96:  // BYTEARRAY8 (in-band protocol 5 buffer)
      if (!ReadUnsigned(8, &count)) return false;
      return ReadCountedBytes(count, Kind::kBytes);
    case 0x8c:
      if (!ReadUnsigned(1, &count)) return false;
      return ReadCountedBytes(count, Kind::kStr);
    case 'X':
      if (!ReadUnsigned(4, &count)) return false;
      return ReadCountedBytes(count, Kind::kStr);
    case 0x8d:
      if (!ReadUnsigned(8, &count)) return false;
      return ReadCountedBytes(count, Kind::kStr);

    case ')':
      return Push(New(Kind::kTuple));
    case 't':
      if (!PopToMark(&items)) return false;
      object = New(Kind::kTuple);
      if (object == nullptr) return false;
      object->items = std::move(items);
      return Push(object);
    case 0x85:
    case 0x86:
    case 0x87: {
      const size_t n = static_cast<size_t>(opcode - 0x84);
      const size_t base = marks_.empty() ? 0 : marks_.back();
      if (stack_.size() < base + n) {
        return FailHere("needs " + std::to_string(n) + " values above the last MARK, has " +
                        std::to_string(stack_.size() - base));
      }
      object = New(Kind::kTuple);
      if (object == nullptr) return false;
      object->items.assign(stack_.end() - static_cast<std::ptrdiff_t>(n), stack_.end());
      stack_.resize(stack_.size() - n);
      return Push(object);
    }
    case ']':
      return Push(New(Kind::kList));
    case 'l':
      if (!PopToMark(&items)) return false;
      object = New(Kind::kList);
      if (object == nullptr) return false;
      object->items = std::move(items);
      return Push(object);
    case 'a': {
      Object* value;
      if (!Pop(&value) || !Top(&object)) return false;
      if (object->kind != Kind::kList) {
        return FailHere("to a " + std::string(KindName(object->kind)) + ", expected a list");
      }
      object->items.push_back(value);
      return true;
    }
    case 'e':
      if (!PopToMark(&items) || !Top(&object)) return false;
      if (object->kind != Kind::kList) {
        return FailHere("to a " + std::string(KindName(object->kind)) + ", expected a list");
      }
      object->items.insert(object->items.end(), items.begin(), items.end());
      return true;
    case '}':
      return Push(New(Kind::kDict));
    case 'd':
      if (!PopToMark(&items)) return false;
      object = New(Kind::kDict);
      if (object == nullptr || !DoSetItems(object, items)) return false;
      return Push(object);
    case 's': {
      Object* value;
      Object* key;
      if (!Pop(&value) || !Pop(&key) || !Top(&object)) return false;
      return DoSetItems(object, {key, value});
    }
    case 'u':
      if (!PopToMark(&items) || !Top(&object)) return false;
      return DoSetItems(object, items);

    case 'g': {
      if (!ReadLine(&line)) return false;
      int64_t index;
      if (!ParseDecimal(line, &index) || index < 0) {
        return FailHere("argument '" + Printable(line) + "' is not a memo index");
      }
      return DoMemoGet(static_cast<uint64_t>(index));
    }
    case 'h':
    case 'j':
      if (!ReadUnsigned(opcode == 'h' ? 1 : 4, &count)) return false;
      return DoMemoGet(count);
    case 'p': {
      if (!ReadLine(&line)) return false;
      int64_t index;
      if (!ParseDecimal(line, &index) || index < 0) {
        return FailHere("argument '" + Printable(line) + "' is not a memo index");
      }
      return DoMemoPut(static_cast<uint64_t>(index));
    }
    case 'q':
    case 'r':
      if (!ReadUnsigned(opcode == 'q' ? 1 : 4, &count)) return false;
      return DoMemoPut(count);
    case 0x94:  // MEMOIZE
      return DoMemoPut(memo_.size());

    case 'c': {
      std::string_view module;
      if (!ReadLine(&module) || !ReadLine(&line)) return false;
      return DoGlobal(module, line);
    }
    case 0x93: {  // STACK_GLOBAL
      Object* name;
      Object* module;
      if (!Pop(&name) || !Pop(&module)) return false;
      if (module->kind != Kind::kStr || name->kind != Kind::kStr) {
        return FailHere("of (" + std::string(KindName(module->kind)) + ", " + KindName(name->kind) +
                        "), expected two str");
      }
      return DoGlobal(module->text, name->text);
    }
    case 'R':
      return DoReduce();
    case 'b':
      return DoBuild();

    case 'i': {  // INST names a class like GLOBAL does: say which
      std::string_view module;
      if (ReadLine(&module) && ReadLine(&line)) {
        return FailHere("'" + Printable(module) + " " + Printable(line) +
                        "' is not allowed (INST instantiates arbitrary classes)");
      }
      return false;
    }
    default: {
      const char* name = OpcodeName(opcode);
      if (name != nullptr) {
        return FailHere("is not supported (a dict of numpy arrays does not need it)");
      }
      static const char kHex[] = "0123456789abcdef";
      std::string text = "unknown opcode 0x";
      text += kHex[opcode >> 4];
      text += kHex[opcode & 15];
      if (opcode >= 0x20 && opcode < 0x7f)
        text += std::string(" ('") + static_cast<char>(opcode) + "')";
      return Fail(text);
    }
  }
}

// Dict values that are arrays become NdArrays; Python numbers (int, bool, float) become 0-d f8
// arrays; anything else (strings, lists, None, nested dicts) is skipped.
bool Unpickler::Finish(Object* result, ArrayDict* arrays) {
  // Later SETITEMs of a key win, as in Python.
  std::map<std::string, Object*> values;
  if (result->kind == Kind::kArray) {
    values[""] = result;
  } else if (result->kind == Kind::kDict) {
    for (size_t i = 0; i + 1 < result->items.size(); i += 2) {
      const Object* key = result->items[i];
      if (!IsText(key)) {
        error_ = name_ + ": dict key number " + std::to_string(i / 2) + " is a " +
                 KindName(key->kind) + ", expected a string";
        return false;
      }
      values[key->text] = result->items[i + 1];
    }
  } else {
    error_ = name_ + ": the pickle holds a " + KindName(result->kind) +
             ", expected a dict of numpy arrays or one array";
    return false;
  }
  // An array object named by several keys is copied for all but its last use, then moved.
  std::unordered_map<const Object*, int> uses;
  for (const auto& [key, value] : values) ++uses[value];
  arrays->clear();
  for (const auto& [key, value] : values) {
    if (value->kind == Kind::kArray) {
      if (!value->flag) {
        error_ = name_ + ": key '" + Printable(key) + "': array was never given its state (BUILD)";
        return false;
      }
      if (--uses[value] == 0) {
        (*arrays)[key] = std::move(*value->array);
      } else {
        if (!Charge(value->array->bytes.size())) {
          error_ += " at key '" + Printable(key) + "'";
          return false;
        }
        (*arrays)[key] = *value->array;
      }
    } else if (value->kind == Kind::kInt || value->kind == Kind::kBool ||
               value->kind == Kind::kFloat) {
      NdArray scalar;
      scalar.dtype = DType::kFloat64;
      const double number =
          value->kind == Kind::kFloat ? value->real : static_cast<double>(IntegralValue(value));
      scalar.bytes.resize(sizeof(number));
      std::memcpy(scalar.bytes.data(), &number, sizeof(number));
      (*arrays)[key] = std::move(scalar);
    }
  }
  return true;
}

bool Unpickler::Run(ArrayDict* arrays, std::string* error) {
  while (!stopped_) {
    if (pos_ >= size_) {
      op_offset_ = pos_;
      op_name_ = "";
      *error =
          name_ + ": byte " + std::to_string(pos_) +
          (size_ == 0 ? ": empty file, not a pickle" : ": truncated: the file ends before STOP");
      return false;
    }
    op_offset_ = pos_;
    const uint8_t opcode = data_[pos_++];
    const char* name = OpcodeName(opcode);
    op_name_ = name != nullptr ? name : "?";
    if (!DoOpcode(opcode)) {
      *error = error_;
      return false;
    }
  }
  ArrayDict parsed;
  if (!Finish(result_, &parsed)) {
    *error = error_;
    return false;
  }
  *arrays = std::move(parsed);
  return true;
}

}  // namespace

bool ParsePickle(const uint8_t* data, size_t size, const std::string& name, ArrayDict* arrays,
                 std::string* error) {
  static const uint8_t kEmpty = 0;
  Unpickler unpickler(data != nullptr ? data : &kEmpty, data != nullptr ? size : 0, name);
  return unpickler.Run(arrays, error);
}

bool ReadPickleFile(const std::string& path, ArrayDict* arrays, std::string* error) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) {
    *error = path + ": cannot open: " + std::strerror(errno);
    return false;
  }
  struct stat info;
  if (fstat(fileno(file), &info) != 0 || !S_ISREG(info.st_mode)) {
    std::fclose(file);
    *error = path + ": not a regular file";
    return false;
  }
  const uint64_t size = static_cast<uint64_t>(info.st_size);
  if (size > kMaxFileBytes) {
    std::fclose(file);
    *error = path + ": file is " + std::to_string(size) + " bytes; pickles over 4 GiB are refused";
    return false;
  }
  if (size == 0) {
    std::fclose(file);
    return ParsePickle(nullptr, 0, path, arrays, error);
  }
  // Mapped rather than read: camera pickles run to hundreds of MB, and a copy costs a second pass
  // over them. MAP_PRIVATE keeps the parser's view fixed even if the file changes underneath.
  void* mapped = mmap(nullptr, static_cast<size_t>(size), PROT_READ, MAP_PRIVATE, fileno(file), 0);
  std::fclose(file);
  if (mapped == MAP_FAILED) {
    *error = path + ": cannot map " + std::to_string(size) + " bytes: " + std::strerror(errno);
    return false;
  }
  madvise(mapped, static_cast<size_t>(size), MADV_SEQUENTIAL);
  const bool ok = ParsePickle(static_cast<const uint8_t*>(mapped), static_cast<size_t>(size), path,
                              arrays, error);
  munmap(mapped, static_cast<size_t>(size));
  return ok;
}

}  // namespace orientrack
