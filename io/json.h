// JSON for the tools' summaries, on nlohmann::ordered_json (keys stay in the order they were
// added).
//
// Reading (ParseJsonObject, ReadJsonObjectFile): nlohmann's strict RFC 8259 parser (no comments,
// trailing commas, NaN, leading zeros, lone surrogates or invalid UTF-8), plus what it does not
// check by itself: the top level must be an object, duplicate keys are rejected and nesting is
// limited to kMaxJsonDepth (a parser callback). No nlohmann exception leaves these functions: a
// failure is `false` and an error naming the input and, where nlohmann gives it, the byte.
//
// Writing (JsonToText): numbers in the shortest form that reads back to the same double,
// non-finite numbers as null (JSON has no NaN), bytes that are not UTF-8 as U+FFFD.
//
// Typed fields for a schema's FromJson (ReadJsonField): false with *error naming the key,
// "key 'samples': missing" or "key 'samples': expected an unsigned integer, got a string".
#ifndef ORIENTRACK_IO_JSON_H_
#define ORIENTRACK_IO_JSON_H_

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/json_fields.h"

namespace orientrack {

// Arrays and objects nested deeper than this are rejected by the reader; the top-level object
// is level 1.
constexpr int kMaxJsonDepth = 64;

// `name` (a file name) prefixes error messages:
// "summary.json: byte 14: syntax error while parsing object separator - ...".
[[nodiscard]] bool ParseJsonObject(const std::string& text, const std::string& name,
                                   nlohmann::ordered_json* object, std::string* error);
// Reads the whole file (at most 64 MiB) and parses it; errors name the path.
[[nodiscard]] bool ReadJsonObjectFile(const std::string& path, nlohmann::ordered_json* object,
                                      std::string* error);

// one_line: no newlines (one JSON line, as tools print to stdout). Otherwise indented by two
// spaces per level. No trailing newline either way.
std::string JsonToText(const nlohmann::ordered_json& value, bool one_line);

}  // namespace orientrack

#endif  // ORIENTRACK_IO_JSON_H_
