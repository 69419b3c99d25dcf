#include "io/json.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <fstream>
#include <limits>
#include <set>
#include <utility>

namespace orientrack {
namespace {

using nlohmann::ordered_json;

constexpr int64_t kMaxJsonFileBytes = int64_t{64} << 20;

// What the parser callback rejects; caught in ParseJsonObject with the other exceptions.
class JsonRuleError : public std::exception {
 public:
  explicit JsonRuleError(std::string message) : message_(std::move(message)) {}
  const char* what() const noexcept override { return message_.c_str(); }

 private:
  std::string message_;
};

// "[json.exception.parse_error.101] parse error at ..." -> "parse error at ...".
std::string WithoutExceptionId(const char* what) {
  std::string text = what;
  if (!text.empty() && text[0] == '[') {
    const size_t end = text.find("] ");
    if (end != std::string::npos) text.erase(0, end + 2);
  }
  return text;
}

// nlohmann writes non-finite numbers as null and doubles in the shortest round-trip form.
std::string Dump(const ordered_json& value) {
  return value.dump(-1, ' ', /*ensure_ascii=*/false, ordered_json::error_handler_t::replace);
}

// Two spaces per level, as nlohmann's dump(2), except that an array of scalars stays on one line
// ([0.1, 2.0, null]): summaries hold long cost series and 3-vectors. Recursion is bounded by the
// depth of what the project writes (and of what the reader accepts, kMaxJsonDepth).
void AppendIndented(const ordered_json& value, int level, std::string* text) {
  const std::string inner(2 * (level + 1), ' ');
  const std::string outer(2 * level, ' ');
  if (value.is_object() && !value.empty()) {
    *text += "{\n";
    bool first = true;
    for (auto it = value.begin(); it != value.end(); ++it) {
      *text += (first ? "" : ",\n") + inner + Dump(ordered_json(it.key())) + ": ";
      AppendIndented(it.value(), level + 1, text);
      first = false;
    }
    *text += "\n" + outer + "}";
  } else if (value.is_array() && !value.empty()) {
    const bool scalars = std::none_of(value.begin(), value.end(), [](const ordered_json& e) {
      return e.is_structured();
    });
    if (scalars) {
      *text += "[";
      for (size_t k = 0; k < value.size(); ++k) *text += (k ? ", " : "") + Dump(value[k]);
      *text += "]";
      return;
    }
    *text += "[\n";
    for (size_t k = 0; k < value.size(); ++k) {
      *text += (k ? ",\n" : "") + inner;
      AppendIndented(value[k], level + 1, text);
    }
    *text += "\n" + outer + "]";
  } else {
    *text += Dump(value);
  }
}

}  // namespace

bool ParseJsonObject(const std::string& text, const std::string& name, ordered_json* object,
                     std::string* error) {
  // Keys seen so far in each object being read, innermost last.
  std::vector<std::set<std::string>> keys;
  const ordered_json::parser_callback_t enforce_rules = [&keys](int depth,
                                                                ordered_json::parse_event_t event,
                                                                ordered_json& parsed) {
    using Event = ordered_json::parse_event_t;
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        // depth = containers already open; this one is level depth + 1.
        if (depth + 1 > kMaxJsonDepth) {
          throw JsonRuleError("nesting deeper than " + std::to_string(kMaxJsonDepth) + " levels");
        }
        if (event == Event::object_start) keys.emplace_back();
        break;
      case Event::key:
        if (!keys.back().insert(parsed.get<std::string>()).second) {
          throw JsonRuleError("duplicate key \"" + parsed.get<std::string>() + "\"");
        }
        break;
      case Event::object_end:
        keys.pop_back();
        break;
      case Event::array_end:
      case Event::value:
        break;
    }
    return true;
  };
  try {
    ordered_json parsed = ordered_json::parse(text, enforce_rules, /*allow_exceptions=*/true,
                                              /*ignore_comments=*/false);
    if (!parsed.is_object()) {
      *error = name + ": the top level must be an object, got " + JsonTypeWithArticle(parsed);
      return false;
    }
    *object = std::move(parsed);
    return true;
  } catch (const ordered_json::parse_error& e) {
    *error = name + ": byte " + std::to_string(e.byte) + ": " + WithoutExceptionId(e.what());
  } catch (const ordered_json::exception& e) {
    *error = name + ": " + WithoutExceptionId(e.what());
  } catch (const JsonRuleError& e) {
    *error = name + ": " + e.what();
  } catch (const std::bad_alloc&) {
    *error = name + ": out of memory while parsing";
  }
  return false;
}

bool ReadJsonObjectFile(const std::string& path, ordered_json* object, std::string* error) {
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

std::string JsonToText(const ordered_json& value, bool one_line) {
  if (one_line) return Dump(value);
  std::string text;
  AppendIndented(value, 0, &text);
  return text;
}

}  // namespace orientrack
