#include "core/json_fields.h"

#include <cstdint>
#include <limits>
#include <utility>

namespace orientrack {
namespace {

using nlohmann::ordered_json;


bool Missing(const std::string& key, std::string* error) {
  *error = "key '" + key + "': missing";
  return false;
}

bool WrongType(const std::string& what, const char* expected, const ordered_json& value,
               std::string* error) {
  *error = what + ": expected " + expected + ", got " + JsonTypeWithArticle(value);
  return false;
}

// nullptr (and *error set) when object is not an object or has no such key.
const ordered_json* Find(const ordered_json& object, const std::string& key, std::string* error) {
  if (!object.is_object()) {
    *error = "expected an object, got " + JsonTypeWithArticle(object);
    return nullptr;
  }
  const auto it = object.find(key);
  if (it == object.end()) {
    Missing(key, error);
    return nullptr;
  }
  return &*it;
}

bool ReadInteger(const ordered_json& object, const std::string& key, int64_t min, uint64_t max,
                 const char* expected, uint64_t* magnitude, bool* negative, std::string* error) {
  const ordered_json* value = Find(object, key, error);
  if (value == nullptr) return false;
  const std::string what = "key '" + key + "'";
  // Written from a signed type, a non-negative value is number_integer, not number_unsigned.
  if (value->is_number_unsigned() || (value->is_number_integer() && value->get<int64_t>() >= 0)) {
    const uint64_t v = value->get<uint64_t>();
    if (v > max) {
      *error = what + ": " + std::to_string(v) + " is out of range (at most " +
               std::to_string(max) + ")";
      return false;
    }
    *magnitude = v;
    *negative = false;
    return true;
  }
  if (value->is_number_integer()) {  // negative
    const int64_t v = value->get<int64_t>();
    if (v < min) {
      *error = what + ": " + std::to_string(v) + " is out of range (at least " +
               std::to_string(min) + ")";
      return false;
    }
    *magnitude = static_cast<uint64_t>(-(v + 1)) + 1;
    *negative = true;
    return true;
  }
  return WrongType(what, expected, *value, error);
}

}  // namespace

std::string JsonTypeWithArticle(const nlohmann::ordered_json& value) {
  const char* type_name = value.type_name();
  const char first = type_name[0];
  const bool vowel = first == 'a' || first == 'e' || first == 'i' || first == 'o' || first == 'u';
  return std::string(vowel ? "an " : "a ") + type_name;
}

bool ReadJsonField(const ordered_json& object, const std::string& key, double* value,
                   std::string* error) {
  const ordered_json* field = Find(object, key, error);
  if (field == nullptr) return false;
  if (field->is_null()) {
    *value = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  if (!field->is_number()) return WrongType("key '" + key + "'", "a number", *field, error);
  *value = field->get<double>();
  return true;
}

bool ReadJsonField(const ordered_json& object, const std::string& key, int* value,
                   std::string* error) {
  uint64_t magnitude = 0;
  bool negative = false;
  if (!ReadInteger(object, key, std::numeric_limits<int>::min(),
                   static_cast<uint64_t>(std::numeric_limits<int>::max()), "an integer", &magnitude,
                   &negative, error)) {
    return false;
  }
  *value =
      negative ? static_cast<int>(-static_cast<int64_t>(magnitude)) : static_cast<int>(magnitude);
  return true;
}

bool ReadJsonField(const ordered_json& object, const std::string& key, size_t* value,
                   std::string* error) {
  uint64_t magnitude = 0;
  bool negative = false;
  if (!ReadInteger(object, key, 0, std::numeric_limits<size_t>::max(), "an unsigned integer",
                   &magnitude, &negative, error)) {
    return false;
  }
  *value = static_cast<size_t>(magnitude);
  return true;
}

bool ReadJsonField(const ordered_json& object, const std::string& key, bool* value,
                   std::string* error) {
  const ordered_json* field = Find(object, key, error);
  if (field == nullptr) return false;
  if (!field->is_boolean()) return WrongType("key '" + key + "'", "a boolean", *field, error);
  *value = field->get<bool>();
  return true;
}

bool ReadJsonField(const ordered_json& object, const std::string& key, std::string* value,
                   std::string* error) {
  const ordered_json* field = Find(object, key, error);
  if (field == nullptr) return false;
  if (!field->is_string()) return WrongType("key '" + key + "'", "a string", *field, error);
  *value = field->get<std::string>();
  return true;
}

bool ReadJsonField(const ordered_json& object, const std::string& key, std::vector<double>* values,
                   std::string* error) {
  const ordered_json* field = Find(object, key, error);
  if (field == nullptr) return false;
  return JsonToNumbers(*field, "key '" + key + "'", values, error);
}

bool JsonToNumbers(const ordered_json& array, const std::string& what, std::vector<double>* values,
                   std::string* error) {
  if (!array.is_array()) return WrongType(what, "an array of numbers", array, error);
  std::vector<double> numbers;
  numbers.reserve(array.size());
  for (size_t k = 0; k < array.size(); ++k) {
    const ordered_json& element = array[k];
    if (element.is_null()) {
      numbers.push_back(std::numeric_limits<double>::quiet_NaN());
    } else if (element.is_number()) {
      numbers.push_back(element.get<double>());
    } else {
      return WrongType(what + ": element " + std::to_string(k), "a number", element, error);
    }
  }
  *values = std::move(numbers);
  return true;
}

}  // namespace orientrack
