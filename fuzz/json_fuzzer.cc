// libFuzzer target: the JSON reader on arbitrary bytes; whatever parses must write back and
// re-parse to the same text (summaries are read back by evaluate_trajectory).
#include <cstddef>
#include <cstdint>
#include <string>

#include "io/json.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  orientrack::JsonObject object;
  std::string error;
  if (!orientrack::ParseJsonObject(text, "fuzz", &object, &error)) return 0;
  for (const bool one_line : {true, false}) {
    orientrack::JsonObject again;
    if (!orientrack::ParseJsonObject(object.ToString(one_line), "again", &again, &error)) {
      __builtin_trap();
    }
    if (again.ToString(true) != object.ToString(true)) __builtin_trap();
  }
  return 0;
}
