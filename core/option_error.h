// The message every options struct's IsValid() sets, in one form: "Type::field = value: rule",
// e.g. "ModelOptions::gyro_noise_rad_s_sqrt_hz = -1: must be > 0". Tools turn it into the
// flag's words "--field=value: rule" (tools/cli.h, OptionErrorAsFlag), so keep the form.
#ifndef ORIENTRACK_CORE_OPTION_ERROR_H_
#define ORIENTRACK_CORE_OPTION_ERROR_H_

#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <string>
#include <string_view>

namespace orientrack {

// "Type::field = value: rule"; the value as printf's %g (integers up to 6 digits print exactly).
inline std::string OptionError(std::string_view type, std::string_view field, double value,
                               std::string_view rule) {
  char number[32];
  std::snprintf(number, sizeof(number), "%g", value);
  std::string message;
  message.reserve(type.size() + field.size() + rule.size() + 40);
  message.append(type).append("::").append(field).append(" = ").append(number).append(": ");
  message.append(rule);
  return message;
}

// Sets *error (unless null) to OptionError(type, field, value, rule) and returns false, so that
// IsValid() can `return FailOption(...)`.
inline bool FailOption(std::string_view type, std::string_view field, double value,
                       std::string_view rule, std::string* error) {
  if (error != nullptr) *error = OptionError(type, field, value, rule);
  return false;
}

// One number an IsValid() checks: finite, and > 0 (positive) or >= 0.
struct RangeCheck {
  const char* field;
  double value;
  bool positive;
};

// The first check that fails, as FailOption(type, field, value, "must be finite" / "must be > 0"
// / "must be >= 0"); true when all pass.
[[nodiscard]] inline bool CheckRanges(std::string_view type,
                                      std::initializer_list<RangeCheck> checks,
                                      std::string* error) {
  for (const RangeCheck& check : checks) {
    if (!std::isfinite(check.value)) {
      return FailOption(type, check.field, check.value, "must be finite", error);
    }
    if (check.positive ? !(check.value > 0) : !(check.value >= 0)) {
      return FailOption(type, check.field, check.value,
                        check.positive ? "must be > 0" : "must be >= 0", error);
    }
  }
  return true;
}

}  // namespace orientrack

#endif  // ORIENTRACK_CORE_OPTION_ERROR_H_
