// Typed access to the fields of a parsed JSON object, for the schema types' FromJson (the
// estimator's SolveSummary, say). Errors name the key and what was found, e.g.
// "key 'iterations': expected an integer, got a string". Parsing text and files is io's
// (io/json.h), since that is a file format.
#ifndef ORIENTRACK_CORE_JSON_FIELDS_H_
#define ORIENTRACK_CORE_JSON_FIELDS_H_

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace orientrack {

// The value's JSON type with its article, for messages: "a number", "an array", "an object".
std::string JsonTypeWithArticle(const nlohmann::ordered_json& value);

// Typed reads of object[key]. A number field reads null back as NaN (the writer's non-finite);
// integer fields take only integers (no fraction, no exponent), in range.
[[nodiscard]] bool ReadJsonField(const nlohmann::ordered_json& object, const std::string& key,
                                 double* value, std::string* error);
[[nodiscard]] bool ReadJsonField(const nlohmann::ordered_json& object, const std::string& key,
                                 int* value, std::string* error);
[[nodiscard]] bool ReadJsonField(const nlohmann::ordered_json& object, const std::string& key,
                                 size_t* value, std::string* error);
[[nodiscard]] bool ReadJsonField(const nlohmann::ordered_json& object, const std::string& key,
                                 bool* value, std::string* error);
[[nodiscard]] bool ReadJsonField(const nlohmann::ordered_json& object, const std::string& key,
                                 std::string* value, std::string* error);
// An array of numbers (null elements read as NaN); an error names the element.
[[nodiscard]] bool ReadJsonField(const nlohmann::ordered_json& object, const std::string& key,
                                 std::vector<double>* values, std::string* error);

// An array of numbers or nulls (null as NaN) into *values; false (values untouched) otherwise.
// `what` names the value in *error: "key 'iteration_costs'" -> "key 'iteration_costs': element 2:
// expected a number, got a string".
[[nodiscard]] bool JsonToNumbers(const nlohmann::ordered_json& array, const std::string& what,
                                 std::vector<double>* values, std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_CORE_JSON_FIELDS_H_
