// Numbers in file contents, read the same whatever the process locale: std::from_chars, never
// strtod/stod/atof (which follow LC_NUMERIC, so that under a German or French locale "1.5" reads
// as 1 and "1,5" as 1.5).
#ifndef ORIENTRACK_IO_PARSE_NUMBER_H_
#define ORIENTRACK_IO_PARSE_NUMBER_H_

#include <charconv>
#include <cmath>
#include <cstdint>
#include <string_view>
#include <system_error>

namespace orientrack {

enum class NumberParse { kOk, kNotANumber, kOutOfRange, kNotFinite };

// The whole of `text` as a decimal double ("1.5", "-2", "+3e-3", ".5"); no spaces, no hex, no
// decimal comma. kNotFinite for "nan"/"inf", kOutOfRange past the double range (1e999, 1e-999).
// *value is set only on kOk.
[[nodiscard]] inline NumberParse ParseDouble(std::string_view text, double* value) {
  // from_chars takes no leading '+'; accept one, but not "+-1" or "++1".
  if (!text.empty() && text.front() == '+') {
    text.remove_prefix(1);
    if (!text.empty() && (text.front() == '+' || text.front() == '-')) {
      return NumberParse::kNotANumber;
    }
  }
  if (text.empty()) return NumberParse::kNotANumber;
  double parsed = 0.0;
  const char* end = text.data() + text.size();
  const std::from_chars_result result =
      std::from_chars(text.data(), end, parsed, std::chars_format::general);
  if (result.ec == std::errc::result_out_of_range && result.ptr == end) {
    return NumberParse::kOutOfRange;
  }
  if (result.ec != std::errc() || result.ptr != end) return NumberParse::kNotANumber;
  if (!std::isfinite(parsed)) return NumberParse::kNotFinite;
  *value = parsed;
  return NumberParse::kOk;
}

// Integer nanoseconds (the ASL dataset layout's timestamps: digits only, no sign, up to 19 of
// them) as seconds: the whole seconds and the nanoseconds converted apart, so that the result is
// the double nearest the exact time. False for anything else.
[[nodiscard]] inline bool ParseNanosecondsAsSeconds(std::string_view text, double* seconds) {
  if (text.empty() || text.size() > 19) return false;
  for (const char c : text) {
    if (c < '0' || c > '9') return false;
  }
  int64_t ns = 0;
  const std::from_chars_result result = std::from_chars(text.data(), text.data() + text.size(), ns);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size()) return false;
  *seconds = static_cast<double>(ns / 1000000000) + static_cast<double>(ns % 1000000000) * 1e-9;
  return true;
}

}  // namespace orientrack

#endif  // ORIENTRACK_IO_PARSE_NUMBER_H_
