// A small JSON writer for the tools' summaries, and a strict reader that takes them back.
//
// Writing: objects keep the order keys were added in; numbers are printed with the fewest digits
// that read back to the same double (at most 17); non-finite numbers become null (JSON has no
// NaN); strings are escaped (control characters as \uXXXX, bytes that are not UTF-8 as U+FFFD).
//
//   JsonObject summary;
//   summary.Add("backend", "ceres").Add("iterations", 12)
//          .Add("gyro_bias_rad_s", std::vector<double>{bias.x(), bias.y(), bias.z()});
//   std::cout << summary.ToString(/*one_line=*/true) << "\n";
//
// Reading (ParseJsonObject): RFC 8259 strict (no comments, trailing commas, NaN, leading zeros,
// lone surrogates or invalid UTF-8), top level must be an object, duplicate keys are rejected,
// nesting is limited to kMaxJsonDepth. Errors name the input, line and column.
#ifndef ORIENTRACK_IO_JSON_H_
#define ORIENTRACK_IO_JSON_H_

#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace orientrack {

class JsonObject;

// Arrays and objects nested deeper than this are rejected by the reader (no stack exhaustion on
// hostile input).
constexpr int kMaxJsonDepth = 64;

class JsonValue {
 public:
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };

  JsonValue() = default;  // null
  static JsonValue Null() { return JsonValue(); }
  static JsonValue Bool(bool value);
  static JsonValue Number(double value);    // non-finite is written as null
  static JsonValue Integer(int64_t value);  // written exactly (no %g rounding)
  static JsonValue String(std::string value);
  static JsonValue Array(std::vector<JsonValue> values);
  static JsonValue NumberArray(const std::vector<double>& values);
  static JsonValue Object(JsonObject value);

  JsonValue(const JsonValue& other);
  JsonValue& operator=(const JsonValue& other);
  JsonValue(JsonValue&&) noexcept;
  JsonValue& operator=(JsonValue&&) noexcept;
  ~JsonValue();

  Type type() const { return type_; }
  bool is_null() const { return type_ == Type::kNull; }
  bool is_bool() const { return type_ == Type::kBool; }
  bool is_number() const { return type_ == Type::kNumber; }
  bool is_string() const { return type_ == Type::kString; }
  bool is_array() const { return type_ == Type::kArray; }
  bool is_object() const { return type_ == Type::kObject; }
  // True for numbers read or added as integers that fit int64 exactly.
  bool is_integer() const { return type_ == Type::kNumber && is_integer_; }

  // Accessors abort on the wrong type (programmer error); test the type first on user data.
  bool AsBool() const;
  double AsNumber() const;
  int64_t AsInteger() const;  // is_integer() only
  const std::string& AsString() const;
  const std::vector<JsonValue>& AsArray() const;
  const JsonObject& AsObject() const;

  // Array of numbers (nulls read back as NaN, mirroring the writer). False if this is not an
  // array or an element is neither a number nor null.
  bool GetNumberArray(std::vector<double>* values) const;

  // "number", "string", ...: for error messages.
  static const char* TypeName(Type type);

 private:
  Type type_ = Type::kNull;
  bool bool_ = false;
  bool is_integer_ = false;
  double number_ = 0.0;
  int64_t integer_ = 0;
  std::string string_;
  std::vector<JsonValue> array_;
  std::unique_ptr<JsonObject> object_;
};

class JsonObject {
 public:
  // Adding a key that is already present replaces its value in place (order kept).
  JsonObject& Add(const std::string& key, JsonValue value);
  JsonObject& Add(const std::string& key, double value) {
    return Add(key, JsonValue::Number(value));
  }
  JsonObject& Add(const std::string& key, bool value) { return Add(key, JsonValue::Bool(value)); }
  template <typename T,
            std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool>, int> = 0>
  JsonObject& Add(const std::string& key, T value) {
    return Add(key, JsonValue::Integer(static_cast<int64_t>(value)));
  }
  JsonObject& Add(const std::string& key, const char* value) {
    return Add(key, JsonValue::String(value));
  }
  JsonObject& Add(const std::string& key, const std::string& value) {
    return Add(key, JsonValue::String(value));
  }
  JsonObject& Add(const std::string& key, const std::vector<double>& values) {
    return Add(key, JsonValue::NumberArray(values));
  }
  JsonObject& Add(const std::string& key, JsonObject value) {
    return Add(key, JsonValue::Object(std::move(value)));
  }
  JsonObject& AddNull(const std::string& key) { return Add(key, JsonValue::Null()); }

  // nullptr when absent.
  const JsonValue* Find(const std::string& key) const;
  bool Contains(const std::string& key) const { return Find(key) != nullptr; }
  size_t size() const { return entries_.size(); }
  bool empty() const { return entries_.empty(); }
  const std::vector<std::pair<std::string, JsonValue>>& entries() const { return entries_; }

  // one_line: no newlines (one JSON line, as tools print to stdout). Otherwise indented by two
  // spaces per level, arrays of scalars kept on one line. No trailing newline either way.
  std::string ToString(bool one_line = true) const;

 private:
  std::vector<std::pair<std::string, JsonValue>> entries_;
};

// `name` (a file name) prefixes error messages: "summary.json: line 3, column 14: expected ':'".
[[nodiscard]] bool ParseJsonObject(const std::string& text, const std::string& name,
                                   JsonObject* object, std::string* error);
// Reads the whole file (at most 64 MiB) and parses it.
[[nodiscard]] bool ReadJsonObjectFile(const std::string& path, JsonObject* object,
                                      std::string* error);

// The shortest decimal form of `value` that reads back to the same double; "null" if not finite.
std::string FormatJsonNumber(double value);
// `text` as a quoted JSON string.
std::string QuoteJsonString(const std::string& text);

}  // namespace orientrack

#endif  // ORIENTRACK_IO_JSON_H_
