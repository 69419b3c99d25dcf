// libFuzzer target: the JSON reader (io/json.h) on arbitrary bytes; whatever parses must write
// back and re-parse to the same value, one line and indented (summaries are read back by
// evaluate_trajectory).
#include <cstddef>
#include <cstdint>
#include <string>

#include "io/json.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  nlohmann::ordered_json object;
  std::string error;
  if (!orientrack::ParseJsonObject(text, "fuzz", &object, &error)) return 0;
  const std::string one_line = orientrack::JsonToText(object, /*one_line=*/true);
  for (const bool flat : {true, false}) {
    nlohmann::ordered_json again;
    if (!orientrack::ParseJsonObject(orientrack::JsonToText(object, flat), "again", &again,
                                     &error)) {
      __builtin_trap();
    }
    if (orientrack::JsonToText(again, /*one_line=*/true) != one_line) __builtin_trap();
  }
  return 0;
}
