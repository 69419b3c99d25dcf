// Pickle writers for dicts of numpy arrays, both in numpy's ndarray.__reduce__ layout
// (_reconstruct + BUILD of (1, shape, dtype, is_fortran, data)):
// - protocol 0 reproduces the opcodes Python 2's cPickle wrote for the course files, so that
//   Python 2 and 3 (`pickle.load(f, encoding='latin1')`) read the result as the originals;
// - protocol 4 reproduces what Python 3's C pickler writes for the same dict (`pickle.dumps(d,
//   protocol=4)` with numpy 1.x): raw array bytes in BINBYTES, the rest in FRAMEs, so a file is
//   its array bytes plus a few hundred bytes.
#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <map>
#include <ostream>
#include <string>

#include "core/atomic_file.h"
#include "io/pickle.h"

namespace orientrack {
namespace {

constexpr size_t kFlushBytes = size_t{4} << 20;  // buffered output per write to the file

// Python 2's repr() of a str, one table entry per byte: \\ \' \t \n \r, \xNN for
// non-printables. Built for each quote character.
struct EscapeTable {
  std::array<std::array<char, 4>, 256> text;
  std::array<uint8_t, 256> length;
  explicit EscapeTable(char quote) {
    static const char kHex[] = "0123456789abcdef";
    for (int c = 0; c < 256; ++c) {
      auto& out = text[c];
      if (c == quote || c == '\\') {
        out = {'\\', static_cast<char>(c), 0, 0};
        length[c] = 2;
      } else if (c == '\t' || c == '\n' || c == '\r') {
        out = {'\\', c == '\t' ? 't' : c == '\n' ? 'n' : 'r', 0, 0};
        length[c] = 2;
      } else if (c < 0x20 || c >= 0x7f) {
        out = {'\\', 'x', kHex[c >> 4], kHex[c & 15]};
        length[c] = 4;
      } else {
        out = {static_cast<char>(c), 0, 0, 0};
        length[c] = 1;
      }
    }
  }
};

const EscapeTable& SingleQuoteTable() {
  static const EscapeTable table('\'');
  return table;
}
const EscapeTable& DoubleQuoteTable() {
  static const EscapeTable table('"');
  return table;
}

bool HostIsLittleEndian() {
  const uint16_t probe = 1;
  uint8_t first;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

// numpy's is_fortran flag: set only for arrays that are Fortran- but not C-contiguous.
bool NumpyIsFortran(const NdArray& array) {
  if (!array.fortran_order) return false;
  int non_unit = 0;
  for (int64_t extent : array.shape) {
    if (extent == 0) return false;
    if (extent != 1) ++non_unit;
  }
  return non_unit > 1;
}

class Protocol0Writer {
 public:
  // With a stream, output is flushed to it in large blocks; without, it accumulates in bytes().
  explicit Protocol0Writer(std::ostream* stream) : stream_(stream) {}

  bool WriteAll(const ArrayDict& arrays, std::string* error);
  std::string& bytes() { return out_; }

 private:
  int NextMemo() { return next_memo_++; }
  void Put() { Line("p" + std::to_string(NextMemo())); }
  void Get(int memo) { Line("g" + std::to_string(memo)); }
  void Line(const std::string& text) {
    out_ += text;
    out_ += '\n';
  }
  void String(const char* data, size_t size);  // S'...'\n
  void String(const std::string& text) { String(text.data(), text.size()); }
  bool MaybeFlush();
  void WriteArray(const NdArray& array);

  std::ostream* stream_;
  std::string out_;
  int next_memo_ = 0;
  // Objects Python pickles once and then refers to by memo (the same object on every use).
  int reconstruct_memo_ = -1;
  int ndarray_memo_ = -1;
  int b_memo_ = -1;
  int dtype_type_memo_ = -1;
  std::map<DType, int> dtype_memo_;
  std::map<char, int> byte_order_memo_;
};

void Protocol0Writer::String(const char* data, size_t size) {
  // Python 2 quotes with " only when the text holds ' and no ".
  const bool has_single = size > 0 && std::memchr(data, '\'', size) != nullptr;
  const bool has_double = size > 0 && std::memchr(data, '"', size) != nullptr;
  const char quote = has_single && !has_double ? '"' : '\'';
  const EscapeTable& table = quote == '"' ? DoubleQuoteTable() : SingleQuoteTable();
  out_ += 'S';
  out_ += quote;
  // Escape in blocks so that a stream gets the output in bounded pieces.
  constexpr size_t kBlock = size_t{1} << 20;
  const uint8_t* bytes = reinterpret_cast<const uint8_t*>(data);
  for (size_t start = 0; start < size; start += kBlock) {
    const size_t end = std::min(size, start + kBlock);
    const size_t old_size = out_.size();
    out_.resize(old_size + 4 * (end - start));
    char* cursor = out_.data() + old_size;
    for (size_t i = start; i < end; ++i) {
      const uint8_t c = bytes[i];
      std::memcpy(cursor, table.text[c].data(), 4);  // copies 4, advances by the entry's length
      cursor += table.length[c];
    }
    out_.resize(static_cast<size_t>(cursor - out_.data()));
    MaybeFlush();
  }
  out_ += quote;
  out_ += '\n';
}

bool Protocol0Writer::MaybeFlush() {
  if (stream_ == nullptr || out_.size() < kFlushBytes) return true;
  stream_->write(out_.data(), static_cast<std::streamsize>(out_.size()));
  out_.clear();
  return static_cast<bool>(*stream_);
}

// numpy's layout, e.g. for the first array of a file:
//   cnumpy.core.multiarray\n_reconstruct\np2\n(cnumpy\nndarray\np3\n(I0\ntp4\nS'b'\np5\ntp6\nRp7\n
//   (I1\n(L6L\nL5645L\ntp8\ncnumpy\ndtype\np9\n(S'u2'\np10\nI0\nI1\ntp11\nRp12\n
//   (I3\nS'<'\np13\nNNNI-1\nI-1\nI0\ntp14\nbI01\nS'<data>'\np15\ntp16\nb
// and later uses of the same global, dtype or byte-order string refer to the memo (g2, g9, ...).
void Protocol0Writer::WriteArray(const NdArray& array) {
  if (reconstruct_memo_ < 0) {
    Line("cnumpy.core.multiarray");
    Line("_reconstruct");
    reconstruct_memo_ = NextMemo();
    Line("p" + std::to_string(reconstruct_memo_));
    out_ += "(";
    Line("cnumpy");
    Line("ndarray");
    ndarray_memo_ = NextMemo();
    Line("p" + std::to_string(ndarray_memo_));
    out_ += "(";
    Line("I0");
    out_ += "t";
    Put();
    String("b", 1);
    b_memo_ = NextMemo();
    Line("p" + std::to_string(b_memo_));
  } else {
    Get(reconstruct_memo_);
    out_ += "(";
    Get(ndarray_memo_);
    out_ += "(";
    Line("I0");
    out_ += "t";
    Put();
    Get(b_memo_);
  }
  out_ += "t";
  Put();
  out_ += "R";
  Put();

  // State tuple: (1, shape, dtype, is_fortran, data).
  out_ += "(";
  Line("I1");
  out_ += "(";
  for (int64_t extent : array.shape) Line("L" + std::to_string(extent) + "L");
  out_ += "t";
  if (!array.shape.empty()) Put();  // Python does not memoize the empty tuple

  const auto dtype_found = dtype_memo_.find(array.dtype);
  if (dtype_found != dtype_memo_.end()) {
    Get(dtype_found->second);
  } else {
    if (dtype_type_memo_ < 0) {
      Line("cnumpy");
      Line("dtype");
      dtype_type_memo_ = NextMemo();
      Line("p" + std::to_string(dtype_type_memo_));
    } else {
      Get(dtype_type_memo_);
    }
    out_ += "(";
    String(DTypeName(array.dtype));
    Put();
    Line("I0");
    Line("I1");
    out_ += "t";
    Put();
    out_ += "R";
    const int dtype_memo = NextMemo();
    Line("p" + std::to_string(dtype_memo));
    dtype_memo_[array.dtype] = dtype_memo;
    // dtype state (3, byte order, None, None, None, -1, -1, 0).
    out_ += "(";
    Line("I3");
    const char byte_order = DTypeSize(array.dtype) == 1 ? '|' : HostIsLittleEndian() ? '<' : '>';
    const auto order_found = byte_order_memo_.find(byte_order);
    if (order_found != byte_order_memo_.end()) {
      Get(order_found->second);
    } else {
      String(&byte_order, 1);
      const int order_memo = NextMemo();
      Line("p" + std::to_string(order_memo));
      byte_order_memo_[byte_order] = order_memo;
    }
    out_ += "NNN";
    Line("I-1");
    Line("I-1");
    Line("I0");
    out_ += "t";
    Put();
    out_ += "b";
  }
  Line(NumpyIsFortran(array) ? "I01" : "I00");
  String(reinterpret_cast<const char*>(array.bytes.data()), array.bytes.size());
  Put();
  out_ += "t";
  Put();
  out_ += "b";
}

bool ValidateArray(const std::string& key, const NdArray& array, std::string* error) {
  const std::string where = "key '" + key + "': ";
  if (array.shape.size() > 32) {
    *error = where + "rank " + std::to_string(array.shape.size()) + " exceeds numpy's 32";
    return false;
  }
  uint64_t count = 1;
  for (int64_t extent : array.shape) {
    if (extent < 0) {
      *error = where + "shape " + array.ShapeString() + " has a negative extent";
      return false;
    }
    if (extent != 0 && count > static_cast<uint64_t>(std::numeric_limits<int64_t>::max()) /
                                   static_cast<uint64_t>(extent)) {
      *error = where + "shape " + array.ShapeString() + " overflows 64-bit sizes";
      return false;
    }
    count *= static_cast<uint64_t>(extent);
  }
  const uint64_t needed = count * static_cast<uint64_t>(DTypeSize(array.dtype));
  if (count > static_cast<uint64_t>(std::numeric_limits<int64_t>::max()) / 8 ||
      needed != array.bytes.size()) {
    *error = where + "shape " + array.ShapeString() + " of " + DTypeName(array.dtype) + " needs " +
             std::to_string(needed) + " bytes but the array holds " +
             std::to_string(array.bytes.size());
    return false;
  }
  return true;
}

bool ValidateArrays(const ArrayDict& arrays, std::string* error) {
  for (const auto& [key, array] : arrays) {
    if (!ValidateArray(key, array, error)) return false;
  }
  return true;
}

bool Protocol0Writer::WriteAll(const ArrayDict& arrays, std::string* error) {
  if (!ValidateArrays(arrays, error)) return false;
  // A lone array under "" is written bare, as the reader returns a bare array.
  if (arrays.size() == 1 && arrays.begin()->first.empty()) {
    WriteArray(arrays.begin()->second);
  } else {
    out_ += "(d";
    Put();
    for (const auto& [key, array] : arrays) {
      String(key);
      Put();
      WriteArray(array);
      out_ += "s";
      if (!MaybeFlush()) break;
    }
  }
  out_ += ".";
  if (stream_ != nullptr) {
    stream_->write(out_.data(), static_cast<std::streamsize>(out_.size()));
    out_.clear();
  }
  return true;
}

// Python 3's C pickler at protocol 4 (Modules/_pickle.c): small opcodes are grouped in FRAMEs;
// a bytes payload of 64 KiB or more ends the current frame and is written, with its header,
// outside any frame; every object but the empty tuple is memoized (MEMOIZE) and referred to
// again by BINGET / LONG_BINGET; interned strings ('numpy') and the cached one-character
// strings and bytes ('<', b'b') are the same object on every use, dtypes too.
class Protocol4Writer {
 public:
  explicit Protocol4Writer(std::ostream* stream) : stream_(stream) {}

  bool WriteAll(const ArrayDict& arrays, std::string* error);
  std::string& bytes() { return out_; }

 private:
  static constexpr size_t kFrameHeaderBytes = 9;         // FRAME + uint64 length
  static constexpr size_t kFrameMinBytes = 4;            // shorter frames get no header
  static constexpr size_t kFrameTargetBytes = 64 << 10;  // _pickle.c FRAME_SIZE_TARGET

  void Op(char opcode) {
    StartFrameIfNeeded();
    out_ += opcode;
  }
  void Raw(const void* data, size_t size) {
    StartFrameIfNeeded();
    out_.append(static_cast<const char*>(data), size);
  }
  void Little(uint64_t value, int width) {
    char bytes[8];
    for (int i = 0; i < width; ++i) bytes[i] = static_cast<char>((value >> (8 * i)) & 0xff);
    Raw(bytes, static_cast<size_t>(width));
  }
  int Memoize() {
    Op('\x94');
    return next_memo_++;
  }
  void Get(int memo) {
    if (memo < 256) {
      Op('h');
      Little(static_cast<uint64_t>(memo), 1);
    } else {
      Op('j');
      Little(static_cast<uint64_t>(memo), 4);
    }
  }
  void Int(int64_t value);
  void Unicode(const std::string& text);          // SHORT_BINUNICODE / BINUNICODE, memoized
  void InternedUnicode(const std::string& text);  // the same str object on every use
  void Global(const std::string& module, const std::string& name, int* memo);
  bool Bytes(const uint8_t* data, size_t size);  // SHORT_BINBYTES / BINBYTES / BINBYTES8
  void StartFrameIfNeeded() {
    if (frame_start_ == kNoFrame) {
      frame_start_ = out_.size();
      out_.append(kFrameHeaderBytes, '\0');
    }
  }
  void CommitFrame();
  bool OpcodeBoundary();  // commits a frame that reached the target size
  bool Flush();           // hands complete output to the stream
  bool WriteArray(const NdArray& array);

  static constexpr size_t kNoFrame = static_cast<size_t>(-1);
  std::ostream* stream_;
  std::string out_;
  size_t frame_start_ = kNoFrame;
  int next_memo_ = 0;
  int reconstruct_memo_ = -1;
  int ndarray_memo_ = -1;
  int dtype_type_memo_ = -1;
  int b_memo_ = -1;
  std::map<std::string, int> interned_memo_;
  std::map<DType, int> dtype_memo_;
};

// BININT1, BININT2, BININT, else LONG1 with Python's minimal two's-complement bytes.
void Protocol4Writer::Int(int64_t value) {
  if (value >= 0 && value <= 0xff) {
    Op('K');
    Little(static_cast<uint64_t>(value), 1);
  } else if (value >= 0 && value <= 0xffff) {
    Op('M');
    Little(static_cast<uint64_t>(value), 2);
  } else if (value >= std::numeric_limits<int32_t>::min() &&
             value <= std::numeric_limits<int32_t>::max()) {
    Op('J');
    Little(static_cast<uint64_t>(value), 4);
  } else {
    const uint64_t bits = static_cast<uint64_t>(value);
    int width = 8;
    // Drop leading bytes that only repeat the sign.
    while (width > 1) {
      const uint8_t top = static_cast<uint8_t>(bits >> (8 * (width - 1)));
      const bool next_negative = ((bits >> (8 * (width - 1) - 1)) & 1) != 0;
      if ((top == 0x00 && !next_negative) || (top == 0xff && next_negative)) {
        --width;
      } else {
        break;
      }
    }
    Op('\x8a');
    Little(static_cast<uint64_t>(width), 1);
    Little(bits, width);
  }
}

void Protocol4Writer::Unicode(const std::string& text) {
  if (text.size() < 256) {
    Op('\x8c');
    Little(text.size(), 1);
  } else {
    Op('X');
    Little(text.size(), 4);
  }
  Raw(text.data(), text.size());
  Memoize();
}

void Protocol4Writer::InternedUnicode(const std::string& text) {
  const auto found = interned_memo_.find(text);
  if (found != interned_memo_.end()) {
    Get(found->second);
    return;
  }
  Unicode(text);
  interned_memo_[text] = next_memo_ - 1;
}

void Protocol4Writer::Global(const std::string& module, const std::string& name, int* memo) {
  if (*memo >= 0) {
    Get(*memo);
    return;
  }
  InternedUnicode(module);
  InternedUnicode(name);
  Op('\x93');  // STACK_GLOBAL
  *memo = Memoize();
}

bool Protocol4Writer::Bytes(const uint8_t* data, size_t size) {
  if (size < kFrameTargetBytes) {
    if (size <= 0xff) {
      Op('C');
      Little(size, 1);
    } else {
      Op('B');
      Little(size, 4);
    }
    Raw(data, size);
    return true;
  }
  CommitFrame();
  // Outside any frame: the header, then the payload straight from the array.
  const bool large = size > 0xffffffffu;
  out_ += large ? '\x8e' : 'B';
  for (int i = 0; i < (large ? 8 : 4); ++i) {
    out_ += static_cast<char>((static_cast<uint64_t>(size) >> (8 * i)) & 0xff);
  }
  if (stream_ == nullptr) {
    out_.append(reinterpret_cast<const char*>(data), size);
    return true;
  }
  if (!Flush()) return false;
  stream_->write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return static_cast<bool>(*stream_);
}

void Protocol4Writer::CommitFrame() {
  if (frame_start_ == kNoFrame) return;
  const size_t length = out_.size() - frame_start_ - kFrameHeaderBytes;
  if (length >= kFrameMinBytes) {
    out_[frame_start_] = '\x95';
    for (size_t i = 0; i < 8; ++i) {
      out_[frame_start_ + 1 + i] =
          static_cast<char>((static_cast<uint64_t>(length) >> (8 * i)) & 0xff);
    }
  } else {
    out_.erase(frame_start_, kFrameHeaderBytes);
  }
  frame_start_ = kNoFrame;
}

bool Protocol4Writer::OpcodeBoundary() {
  if (frame_start_ == kNoFrame ||
      out_.size() - frame_start_ - kFrameHeaderBytes < kFrameTargetBytes) {
    return true;
  }
  CommitFrame();
  return Flush();
}

bool Protocol4Writer::Flush() {
  if (stream_ == nullptr) return true;
  const size_t complete = frame_start_ == kNoFrame ? out_.size() : frame_start_;
  stream_->write(out_.data(), static_cast<std::streamsize>(complete));
  out_.erase(0, complete);
  if (frame_start_ != kNoFrame) frame_start_ = 0;
  return static_cast<bool>(*stream_);
}

// _reconstruct(ndarray, (0,), b'b') then BUILD with (1, shape, dtype, is_fortran, data); the
// dtype is dtype('u1', False, True) with BUILD state (3, '|', None, None, None, -1, -1, 0).
bool Protocol4Writer::WriteArray(const NdArray& array) {
  Global("numpy.core.multiarray", "_reconstruct", &reconstruct_memo_);
  Global("numpy", "ndarray", &ndarray_memo_);
  Int(0);
  Op('\x85');  // TUPLE1
  Memoize();
  if (b_memo_ >= 0) {
    Get(b_memo_);
  } else {
    const uint8_t b = 'b';
    Bytes(&b, 1);
    b_memo_ = Memoize();
  }
  Op('\x87');  // TUPLE3
  Memoize();
  Op('R');
  Memoize();

  Op('(');
  Int(1);
  if (array.shape.empty()) {
    Op(')');  // the empty tuple is a singleton, never memoized
  } else {
    if (array.shape.size() > 3) Op('(');
    for (int64_t extent : array.shape) Int(extent);
    Op(array.shape.size() > 3 ? 't' : static_cast<char>(0x84 + array.shape.size()));
    Memoize();
  }
  const auto dtype_found = dtype_memo_.find(array.dtype);
  if (dtype_found != dtype_memo_.end()) {
    Get(dtype_found->second);
  } else {
    Global("numpy", "dtype", &dtype_type_memo_);
    Unicode(DTypeName(array.dtype));
    Op('\x89');  // NEWFALSE
    Op('\x88');  // NEWTRUE
    Op('\x87');
    Memoize();
    Op('R');
    dtype_memo_[array.dtype] = Memoize();
    Op('(');
    Int(3);
    const char byte_order = DTypeSize(array.dtype) == 1 ? '|' : HostIsLittleEndian() ? '<' : '>';
    InternedUnicode(std::string(1, byte_order));
    Op('N');
    Op('N');
    Op('N');
    Int(-1);
    Int(-1);
    Int(0);
    Op('t');
    Memoize();
    Op('b');
  }
  Op(NumpyIsFortran(array) ? '\x88' : '\x89');
  if (!Bytes(array.bytes.data(), array.bytes.size())) return false;
  Memoize();
  Op('t');
  Memoize();
  Op('b');
  return OpcodeBoundary();
}

bool Protocol4Writer::WriteAll(const ArrayDict& arrays, std::string* error) {
  if (!ValidateArrays(arrays, error)) return false;
  out_ += "\x80\x04";  // PROTO 4, before the first frame
  bool ok = true;
  if (arrays.size() == 1 && arrays.begin()->first.empty()) {
    ok = WriteArray(arrays.begin()->second);
  } else {
    Op('}');
    Memoize();
    // Python's batch_dict_exact: one item with SETITEM, more in MARK ... SETITEMS of 1000.
    if (arrays.size() == 1) {
      Unicode(arrays.begin()->first);
      ok = WriteArray(arrays.begin()->second);
      Op('s');
    } else {
      size_t in_batch = 0;
      for (const auto& [key, array] : arrays) {
        if (in_batch == 0) Op('(');
        Unicode(key);
        if (!(ok = WriteArray(array))) break;
        if (++in_batch == 1000) {
          Op('u');
          in_batch = 0;
        }
      }
      if (ok && in_batch > 0) Op('u');
    }
  }
  if (ok) {
    Op('.');
    CommitFrame();
    ok = Flush();
  }
  if (!ok) *error = "write failed";
  return ok;
}

}  // namespace

bool EncodePickleProtocol4(const ArrayDict& arrays, std::string* bytes, std::string* error) {
  Protocol4Writer writer(nullptr);
  if (!writer.WriteAll(arrays, error)) return false;
  *bytes = std::move(writer.bytes());
  return true;
}

bool WritePickleProtocol4(const std::string& path, const ArrayDict& arrays, std::string* error) {
  std::string why;
  if (!ValidateArrays(arrays, &why)) {
    *error = path + ": " + why;
    return false;
  }
  AtomicFileWriter file(path);
  if (!file.Open(error)) return false;
  Protocol4Writer writer(&file.stream());
  if (!writer.WriteAll(arrays, &why)) {
    *error = path + ": " + why;
    return false;  // the destructor removes the temporary file
  }
  return file.Commit(error);
}

bool EncodePickleProtocol0(const ArrayDict& arrays, std::string* bytes, std::string* error) {
  Protocol0Writer writer(nullptr);
  if (!writer.WriteAll(arrays, error)) return false;
  *bytes = std::move(writer.bytes());
  return true;
}

bool WritePickleProtocol0(const std::string& path, const ArrayDict& arrays, std::string* error) {
  std::string why;
  if (!ValidateArrays(arrays, &why)) {
    *error = path + ": " + why;
    return false;
  }
  AtomicFileWriter file(path);
  if (!file.Open(error)) return false;
  Protocol0Writer writer(&file.stream());
  if (!writer.WriteAll(arrays, &why)) {
    *error = path + ": " + why;
    return false;  // the destructor removes the temporary file
  }
  return file.Commit(error);
}

}  // namespace orientrack
