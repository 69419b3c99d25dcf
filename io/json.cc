#include "io/json.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace orientrack {
namespace {

constexpr int64_t kMaxJsonFileBytes = int64_t{64} << 20;

// Accessor misuse is a programmer error (callers test the type of user data first).
void RequireType(bool ok, JsonValue::Type actual, const char* wanted) {
  if (ok) return;
  std::fprintf(stderr, "JsonValue is a %s, not %s\n", JsonValue::TypeName(actual), wanted);
  std::abort();
}

// Length of the valid UTF-8 sequence starting at text[i] (1..4), or 0 when the bytes there are
// not one (overlong forms, surrogates and code points above U+10FFFF are invalid).
size_t Utf8SequenceLength(const std::string& text, size_t i) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char lead = byte(i);
  if (lead < 0x80) return 1;
  size_t length;
  uint32_t code_point;
  if (lead >= 0xC2 && lead <= 0xDF) {
    length = 2;
    code_point = lead & 0x1F;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    length = 3;
    code_point = lead & 0x0F;
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    length = 4;
    code_point = lead & 0x07;
  } else {
    return 0;
  }
  if (i + length > text.size()) return 0;
  for (size_t k = 1; k < length; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
    code_point = (code_point << 6) | (byte(i + k) & 0x3F);
  }
  if (length == 3 && code_point < 0x800) return 0;  // overlong
  if (length == 4 && (code_point < 0x10000 || code_point > 0x10FFFF)) return 0;
  if (code_point >= 0xD800 && code_point <= 0xDFFF) return 0;  // surrogate
  return length;
}

void AppendUtf8(uint32_t code_point, std::string* out) {
  if (code_point < 0x80) {
    out->push_back(static_cast<char>(code_point));
  } else if (code_point < 0x800) {
    out->push_back(static_cast<char>(0xC0 | (code_point >> 6)));
    out->push_back(static_cast<char>(0x80 | (code_point & 0x3F)));
  } else if (code_point < 0x10000) {
    out->push_back(static_cast<char>(0xE0 | (code_point >> 12)));
    out->push_back(static_cast<char>(0x80 | ((code_point >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (code_point & 0x3F)));
  } else {
    out->push_back(static_cast<char>(0xF0 | (code_point >> 18)));
    out->push_back(static_cast<char>(0x80 | ((code_point >> 12) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | ((code_point >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (code_point & 0x3F)));
  }
}

bool IsScalar(const JsonValue& value) { return !value.is_array() && !value.is_object(); }

void WriteValue(const JsonValue& value, bool one_line, int indent, std::string* out);

void WriteNewline(bool one_line, int indent, std::string* out) {
  if (one_line) return;
  out->push_back('\n');
  out->append(static_cast<size_t>(2 * indent), ' ');
}

void WriteObject(const JsonObject& object, bool one_line, int indent, std::string* out) {
  if (object.empty()) {
    out->append("{}");
    return;
  }
  out->push_back('{');
  bool first = true;
  for (const auto& [key, value] : object.entries()) {
    if (!first) out->append(one_line ? ", " : ",");
    first = false;
    WriteNewline(one_line, indent + 1, out);
    out->append(QuoteJsonString(key));
    out->append(": ");
    WriteValue(value, one_line, indent + 1, out);
  }
  WriteNewline(one_line, indent, out);
  out->push_back('}');
}

void WriteArray(const std::vector<JsonValue>& values, bool one_line, int indent, std::string* out) {
  bool all_scalars = true;
  for (const JsonValue& value : values) all_scalars = all_scalars && IsScalar(value);
  const bool compact = one_line || all_scalars;
  out->push_back('[');
  for (size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out->append(compact ? ", " : ",");
    if (!compact) WriteNewline(false, indent + 1, out);
    WriteValue(values[i], one_line, indent + 1, out);
  }
  if (!compact && !values.empty()) WriteNewline(false, indent, out);
  out->push_back(']');
}

void WriteValue(const JsonValue& value, bool one_line, int indent, std::string* out) {
  switch (value.type()) {
    case JsonValue::Type::kNull:
      out->append("null");
      return;
    case JsonValue::Type::kBool:
      out->append(value.AsBool() ? "true" : "false");
      return;
    case JsonValue::Type::kNumber:
      out->append(value.is_integer() ? std::to_string(value.AsInteger())
                                     : FormatJsonNumber(value.AsNumber()));
      return;
    case JsonValue::Type::kString:
      out->append(QuoteJsonString(value.AsString()));
      return;
    case JsonValue::Type::kArray:
      WriteArray(value.AsArray(), one_line, indent, out);
      return;
    case JsonValue::Type::kObject:
      WriteObject(value.AsObject(), one_line, indent, out);
      return;
  }
}

// Recursive descent over the text; depth is bounded by kMaxJsonDepth.
class Parser {
 public:
  Parser(const std::string& text, const std::string& name) : text_(text), name_(name) {}

  bool ParseTopLevel(JsonObject* object, std::string* error) {
    SkipWhitespace();
    if (AtEnd()) return Fail("empty input, expected a JSON object", error);
    if (Peek() != '{') return Fail("expected '{' (the top level must be an object)", error);
    JsonValue value;
    if (!ParseValue(0, &value, error)) return false;
    SkipWhitespace();
    if (!AtEnd()) return Fail("unexpected text after the top-level object", error);
    *object = value.AsObject();
    return true;
  }

 private:
  bool AtEnd() const { return pos_ >= text_.size(); }
  char Peek() const { return text_[pos_]; }

  void SkipWhitespace() {
    while (!AtEnd() && (Peek() == ' ' || Peek() == '\t' || Peek() == '\n' || Peek() == '\r')) {
      ++pos_;
    }
  }

  // Describes the character at pos_ for messages.
  std::string Found() const {
    if (AtEnd()) return "end of input";
    const unsigned char c = static_cast<unsigned char>(Peek());
    char buffer[32];
    if (c >= 0x20 && c < 0x7F) {
      std::snprintf(buffer, sizeof(buffer), "'%c'", c);
    } else {
      std::snprintf(buffer, sizeof(buffer), "byte 0x%02X", c);
    }
    return buffer;
  }

  bool Fail(const std::string& message, std::string* error) const {
    size_t line = 1, column = 1;
    for (size_t i = 0; i < pos_ && i < text_.size(); ++i) {
      if (text_[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    if (error != nullptr) {
      *error = name_ + ": line " + std::to_string(line) + ", column " + std::to_string(column) +
               ": " + message;
    }
    return false;
  }

  bool ParseValue(int depth, JsonValue* value, std::string* error) {
    SkipWhitespace();
    if (AtEnd()) return Fail("expected a value, got end of input", error);
    switch (Peek()) {
      case '{': {
        if (depth >= kMaxJsonDepth) {
          return Fail("nesting deeper than " + std::to_string(kMaxJsonDepth) + " levels", error);
        }
        JsonObject object;
        if (!ParseObject(depth + 1, &object, error)) return false;
        *value = JsonValue::Object(std::move(object));
        return true;
      }
      case '[': {
        if (depth >= kMaxJsonDepth) {
          return Fail("nesting deeper than " + std::to_string(kMaxJsonDepth) + " levels", error);
        }
        std::vector<JsonValue> values;
        if (!ParseArray(depth + 1, &values, error)) return false;
        *value = JsonValue::Array(std::move(values));
        return true;
      }
      case '"': {
        std::string text;
        if (!ParseString(&text, error)) return false;
        *value = JsonValue::String(std::move(text));
        return true;
      }
      case 't':
        return ParseLiteral("true", JsonValue::Bool(true), value, error);
      case 'f':
        return ParseLiteral("false", JsonValue::Bool(false), value, error);
      case 'n':
        return ParseLiteral("null", JsonValue::Null(), value, error);
      default:
        if (Peek() == '-' || (Peek() >= '0' && Peek() <= '9')) return ParseNumber(value, error);
        return Fail("expected a value, got " + Found(), error);
    }
  }

  bool ParseLiteral(const char* literal, JsonValue literal_value, JsonValue* value,
                    std::string* error) {
    const size_t length = std::strlen(literal);
    if (text_.compare(pos_, length, literal) != 0) {
      return Fail("expected a value, got " + Found(), error);
    }
    pos_ += length;
    *value = std::move(literal_value);
    return true;
  }

  bool ParseObject(int depth, JsonObject* object, std::string* error) {
    ++pos_;  // '{'
    SkipWhitespace();
    if (!AtEnd() && Peek() == '}') {
      ++pos_;
      return true;
    }
    while (true) {
      SkipWhitespace();
      if (AtEnd() || Peek() != '"') return Fail("expected a key string, got " + Found(), error);
      const size_t key_pos = pos_;
      std::string key;
      if (!ParseString(&key, error)) return false;
      if (object->Contains(key)) {
        pos_ = key_pos;
        return Fail("duplicate key " + QuoteJsonString(key), error);
      }
      SkipWhitespace();
      if (AtEnd() || Peek() != ':') return Fail("expected ':', got " + Found(), error);
      ++pos_;
      JsonValue value;
      if (!ParseValue(depth, &value, error)) return false;
      object->Add(key, std::move(value));
      SkipWhitespace();
      if (AtEnd()) return Fail("expected ',' or '}', got end of input", error);
      if (Peek() == '}') {
        ++pos_;
        return true;
      }
      if (Peek() != ',') return Fail("expected ',' or '}', got " + Found(), error);
      ++pos_;
    }
  }

  bool ParseArray(int depth, std::vector<JsonValue>* values, std::string* error) {
    ++pos_;  // '['
    SkipWhitespace();
    if (!AtEnd() && Peek() == ']') {
      ++pos_;
      return true;
    }
    while (true) {
      JsonValue value;
      if (!ParseValue(depth, &value, error)) return false;
      values->push_back(std::move(value));
      SkipWhitespace();
      if (AtEnd()) return Fail("expected ',' or ']', got end of input", error);
      if (Peek() == ']') {
        ++pos_;
        return true;
      }
      if (Peek() != ',') return Fail("expected ',' or ']', got " + Found(), error);
      ++pos_;
    }
  }

  bool ParseHex4(uint32_t* code_unit, std::string* error) {
    if (pos_ + 4 > text_.size()) return Fail("truncated \\u escape", error);
    uint32_t result = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = text_[pos_];
      uint32_t digit;
      if (c >= '0' && c <= '9') {
        digit = static_cast<uint32_t>(c - '0');
      } else if (c >= 'a' && c <= 'f') {
        digit = static_cast<uint32_t>(c - 'a' + 10);
      } else if (c >= 'A' && c <= 'F') {
        digit = static_cast<uint32_t>(c - 'A' + 10);
      } else {
        return Fail("expected a hex digit in \\u escape, got " + Found(), error);
      }
      result = (result << 4) | digit;
      ++pos_;
    }
    *code_unit = result;
    return true;
  }

  bool ParseString(std::string* out, std::string* error) {
    ++pos_;  // opening quote
    while (true) {
      if (AtEnd()) return Fail("unterminated string", error);
      const unsigned char c = static_cast<unsigned char>(Peek());
      if (c == '"') {
        ++pos_;
        return true;
      }
      if (c < 0x20) return Fail("unescaped control character (" + Found() + ") in string", error);
      if (c == '\\') {
        ++pos_;
        if (AtEnd()) return Fail("unterminated string", error);
        const char escape = Peek();
        ++pos_;
        switch (escape) {
          case '"':
            out->push_back('"');
            break;
          case '\\':
            out->push_back('\\');
            break;
          case '/':
            out->push_back('/');
            break;
          case 'b':
            out->push_back('\b');
            break;
          case 'f':
            out->push_back('\f');
            break;
          case 'n':
            out->push_back('\n');
            break;
          case 'r':
            out->push_back('\r');
            break;
          case 't':
            out->push_back('\t');
            break;
          case 'u': {
            uint32_t unit = 0;
            if (!ParseHex4(&unit, error)) return false;
            if (unit >= 0xDC00 && unit <= 0xDFFF) {
              pos_ -= 6;
              return Fail("unpaired low surrogate in \\u escape", error);
            }
            if (unit >= 0xD800 && unit <= 0xDBFF) {
              if (text_.compare(pos_, 2, "\\u") != 0) {
                return Fail("high surrogate not followed by a \\u low surrogate", error);
              }
              pos_ += 2;
              uint32_t low = 0;
              if (!ParseHex4(&low, error)) return false;
              if (low < 0xDC00 || low > 0xDFFF) {
                pos_ -= 6;
                return Fail("high surrogate not followed by a low surrogate", error);
              }
              unit = 0x10000 + ((unit - 0xD800) << 10) + (low - 0xDC00);
            }
            AppendUtf8(unit, out);
            break;
          }
          default:
            pos_ -= 1;
            return Fail("invalid escape \\" + Found(), error);
        }
        continue;
      }
      const size_t length = Utf8SequenceLength(text_, pos_);
      if (length == 0) return Fail("invalid UTF-8 (" + Found() + ") in string", error);
      out->append(text_, pos_, length);
      pos_ += length;
    }
  }

  bool ParseNumber(JsonValue* value, std::string* error) {
    const size_t start = pos_;
    const auto digit = [&]() { return !AtEnd() && Peek() >= '0' && Peek() <= '9'; };
    if (Peek() == '-') ++pos_;
    if (!digit()) return Fail("expected a digit, got " + Found(), error);
    if (Peek() == '0') {
      ++pos_;
      if (digit()) return Fail("leading zero in number", error);
    } else {
      while (digit()) ++pos_;
    }
    bool integral = true;
    if (!AtEnd() && Peek() == '.') {
      integral = false;
      ++pos_;
      if (!digit()) return Fail("expected a digit after '.', got " + Found(), error);
      while (digit()) ++pos_;
    }
    if (!AtEnd() && (Peek() == 'e' || Peek() == 'E')) {
      integral = false;
      ++pos_;
      if (!AtEnd() && (Peek() == '+' || Peek() == '-')) ++pos_;
      if (!digit()) return Fail("expected a digit in exponent, got " + Found(), error);
      while (digit()) ++pos_;
    }
    const std::string literal = text_.substr(start, pos_ - start);
    if (integral) {
      errno = 0;
      char* end = nullptr;
      const long long integer = std::strtoll(literal.c_str(), &end, 10);
      // "-0" stays a double so that its sign survives.
      if (errno == 0 && end == literal.c_str() + literal.size() &&
          !(integer == 0 && literal[0] == '-')) {
        *value = JsonValue::Integer(integer);
        return true;
      }
    }
    const double number = std::strtod(literal.c_str(), nullptr);
    if (!std::isfinite(number)) {
      pos_ = start;
      return Fail("number " + literal + " is out of range", error);
    }
    *value = JsonValue::Number(number);
    return true;
  }

  const std::string& text_;
  const std::string& name_;
  size_t pos_ = 0;
};

}  // namespace

JsonValue JsonValue::Bool(bool value) {
  JsonValue result;
  result.type_ = Type::kBool;
  result.bool_ = value;
  return result;
}

JsonValue JsonValue::Number(double value) {
  JsonValue result;
  result.type_ = Type::kNumber;
  result.number_ = value;
  return result;
}

JsonValue JsonValue::Integer(int64_t value) {
  JsonValue result;
  result.type_ = Type::kNumber;
  result.is_integer_ = true;
  result.integer_ = value;
  result.number_ = static_cast<double>(value);
  return result;
}

JsonValue JsonValue::String(std::string value) {
  JsonValue result;
  result.type_ = Type::kString;
  result.string_ = std::move(value);
  return result;
}

JsonValue JsonValue::Array(std::vector<JsonValue> values) {
  JsonValue result;
  result.type_ = Type::kArray;
  result.array_ = std::move(values);
  return result;
}

JsonValue JsonValue::NumberArray(const std::vector<double>& values) {
  std::vector<JsonValue> elements;
  elements.reserve(values.size());
  for (double value : values) elements.push_back(Number(value));
  return Array(std::move(elements));
}

JsonValue JsonValue::Object(JsonObject value) {
  JsonValue result;
  result.type_ = Type::kObject;
  result.object_ = std::make_unique<JsonObject>(std::move(value));
  return result;
}

JsonValue::JsonValue(const JsonValue& other)
    : type_(other.type_),
      bool_(other.bool_),
      is_integer_(other.is_integer_),
      number_(other.number_),
      integer_(other.integer_),
      string_(other.string_),
      array_(other.array_),
      object_(other.object_ ? std::make_unique<JsonObject>(*other.object_) : nullptr) {}

JsonValue& JsonValue::operator=(const JsonValue& other) {
  if (this != &other) *this = JsonValue(other);
  return *this;
}

JsonValue::JsonValue(JsonValue&&) noexcept = default;
JsonValue& JsonValue::operator=(JsonValue&&) noexcept = default;
JsonValue::~JsonValue() = default;

bool JsonValue::AsBool() const {
  RequireType(is_bool(), type_, "a bool");
  return bool_;
}

double JsonValue::AsNumber() const {
  RequireType(is_number(), type_, "a number");
  return number_;
}

int64_t JsonValue::AsInteger() const {
  RequireType(is_integer(), type_, "an integer");
  return integer_;
}

const std::string& JsonValue::AsString() const {
  RequireType(is_string(), type_, "a string");
  return string_;
}

const std::vector<JsonValue>& JsonValue::AsArray() const {
  RequireType(is_array(), type_, "an array");
  return array_;
}

const JsonObject& JsonValue::AsObject() const {
  RequireType(is_object(), type_, "an object");
  return *object_;
}

bool JsonValue::GetNumberArray(std::vector<double>* values) const {
  if (!is_array()) return false;
  std::vector<double> result;
  result.reserve(array_.size());
  for (const JsonValue& element : array_) {
    if (element.is_number()) {
      result.push_back(element.number_);
    } else if (element.is_null()) {
      result.push_back(std::nan(""));
    } else {
      return false;
    }
  }
  *values = std::move(result);
  return true;
}

const char* JsonValue::TypeName(Type type) {
  switch (type) {
    case Type::kNull:
      return "null";
    case Type::kBool:
      return "bool";
    case Type::kNumber:
      return "number";
    case Type::kString:
      return "string";
    case Type::kArray:
      return "array";
    case Type::kObject:
      return "object";
  }
  return "unknown";
}

JsonObject& JsonObject::Add(const std::string& key, JsonValue value) {
  for (auto& entry : entries_) {
    if (entry.first == key) {
      entry.second = std::move(value);
      return *this;
    }
  }
  entries_.emplace_back(key, std::move(value));
  return *this;
}

const JsonValue* JsonObject::Find(const std::string& key) const {
  for (const auto& entry : entries_) {
    if (entry.first == key) return &entry.second;
  }
  return nullptr;
}

std::string JsonObject::ToString(bool one_line) const {
  std::string out;
  WriteObject(*this, one_line, 0, &out);
  return out;
}

std::string FormatJsonNumber(double value) {
  if (!std::isfinite(value)) return "null";
  char buffer[40];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof(buffer), "%.*g", precision, value);
    if (std::strtod(buffer, nullptr) == value) break;
  }
  return buffer;
}

std::string QuoteJsonString(const std::string& text) {
  std::string out;
  out.reserve(text.size() + 2);
  out.push_back('"');
  size_t i = 0;
  while (i < text.size()) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    switch (c) {
      case '"':
        out.append("\\\"");
        ++i;
        continue;
      case '\\':
        out.append("\\\\");
        ++i;
        continue;
      case '\b':
        out.append("\\b");
        ++i;
        continue;
      case '\f':
        out.append("\\f");
        ++i;
        continue;
      case '\n':
        out.append("\\n");
        ++i;
        continue;
      case '\r':
        out.append("\\r");
        ++i;
        continue;
      case '\t':
        out.append("\\t");
        ++i;
        continue;
      default:
        break;
    }
    if (c < 0x20) {
      char buffer[8];
      std::snprintf(buffer, sizeof(buffer), "\\u%04x", c);
      out.append(buffer);
      ++i;
      continue;
    }
    const size_t length = Utf8SequenceLength(text, i);
    if (length == 0) {
      out.append("\\ufffd");  // not UTF-8: keep the output valid JSON
      ++i;
      continue;
    }
    out.append(text, i, length);
    i += length;
  }
  out.push_back('"');
  return out;
}

bool ParseJsonObject(const std::string& text, const std::string& name, JsonObject* object,
                     std::string* error) {
  JsonObject result;
  Parser parser(text, name);
  if (!parser.ParseTopLevel(&result, error)) return false;
  *object = std::move(result);
  return true;
}

bool ReadJsonObjectFile(const std::string& path, JsonObject* object, std::string* error) {
  std::ifstream stream(path, std::ios::binary);
  if (!stream) {
    *error = path + ": cannot open: " + std::strerror(errno);
    return false;
  }
  stream.seekg(0, std::ios::end);
  const std::streamoff size = stream.tellg();
  if (size < 0) {
    *error = path + ": cannot read (not a regular file?)";
    return false;
  }
  if (size > kMaxJsonFileBytes) {
    *error = path + ": " + std::to_string(size) + " bytes, more than the " +
             std::to_string(kMaxJsonFileBytes) + " a JSON summary may have";
    return false;
  }
  stream.seekg(0, std::ios::beg);
  std::string text(static_cast<size_t>(size), '\0');
  if (size > 0 && !stream.read(&text[0], size)) {
    *error = path + ": read failed";
    return false;
  }
  return ParseJsonObject(text, path, object, error);
}

}  // namespace orientrack
