#include "io/csv.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/calibration.h"
#include "core/quaternion.h"
#include "core/units.h"
#include "io/parse_number.h"

namespace orientrack {
namespace {

struct FormatName {
  TrajectoryCsvFormat format;
  const char* name;
  const char* header;
};
constexpr FormatName kFormatNames[] = {
    {TrajectoryCsvFormat::kQuaternion, "quaternion", "t,qw,qx,qy,qz"},
    {TrajectoryCsvFormat::kEulerZyxDeg, "euler_zyx_deg", "t,roll_deg,pitch_deg,yaw_deg"},
    {TrajectoryCsvFormat::kRotationMatrix, "rotation_matrix",
     "t,r00,r01,r02,r10,r11,r12,r20,r21,r22"}};

// One field of a line: its text (whitespace trimmed) and its 1-based character column.
struct Field {
  std::string text;
  size_t column = 1;
};

bool IsBlank(char c) { return c == ' ' || c == '\t'; }

// A field for messages: printable, at most 40 characters.
std::string Quote(const std::string& text) {
  std::string out = "'";
  for (size_t i = 0; i < text.size() && i < 40; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (std::isprint(c)) {
      out += static_cast<char>(c);
    } else {
      char buffer[8];
      std::snprintf(buffer, sizeof(buffer), "\\x%02x", c);
      out += buffer;
    }
  }
  if (text.size() > 40) out += "...";
  return out + "'";
}

std::vector<Field> SplitFields(const std::string& line) {
  std::vector<Field> fields;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    const size_t end = comma == std::string::npos ? line.size() : comma;
    size_t begin = start;
    size_t stop = end;
    while (begin < stop && IsBlank(line[begin])) ++begin;
    while (stop > begin && IsBlank(line[stop - 1])) --stop;
    fields.push_back({line.substr(begin, stop - begin), begin + 1});
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return fields;
}

// Strict: the whole field must be a decimal floating-point number, finite.
bool ParseNumber(const std::string& where, const std::string& column_name, const Field& field,
                 double* value, std::string* error) {
  const std::string prefix =
      where + ":" + std::to_string(field.column) + ": column '" + column_name + "': ";
  if (field.text.empty()) {
    *error = prefix + "empty field (expected a number)";
    return false;
  }
  for (char c : field.text) {
    if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '+' || c == '-' || c == '.' ||
          c == 'e' || c == 'E')) {
      const bool special =
          std::strchr("nNiI", field.text[field.text.find_first_not_of("+-")]) != nullptr;
      *error = prefix + "expected a finite number, got " + Quote(field.text) +
               (special ? " (NaN and infinity are not allowed)" : "");
      return false;
    }
  }
  double parsed = 0.0;
  switch (ParseDouble(field.text, &parsed)) {
    case NumberParse::kOk:
      *value = parsed;
      return true;
    case NumberParse::kOutOfRange:
    case NumberParse::kNotFinite:
      *error = prefix + "number out of range: " + Quote(field.text);
      return false;
    case NumberParse::kNotANumber:
      break;
  }
  *error = prefix + "expected a number, got " + Quote(field.text);
  return false;
}

// A line as read, without its '\n': a '\r' before it dropped, and on line 1 a UTF-8
// byte-order mark.
void CleanLine(size_t line_number, std::string* line) {
  if (!line->empty() && line->back() == '\r') line->pop_back();
  if (line_number == 1 && line->compare(0, 3, "\xEF\xBB\xBF") == 0) line->erase(0, 3);  // BOM
}

// The next line of `text` from *start (advanced past it), CleanLine'd (*line_number 0 -> 1 on the
// first). False at the end of the text.
bool NextLine(const std::string& text, size_t* start, size_t* line_number, std::string* line) {
  if (*start >= text.size()) return false;
  size_t newline = text.find('\n', *start);
  if (newline == std::string::npos) newline = text.size();
  *line = text.substr(*start, newline - *start);
  *start = newline + 1;
  ++*line_number;
  CleanLine(*line_number, line);
  return true;
}

}  // namespace

// One line at a time: comments ('#') and blank lines skipped, the first other line must be the
// header; every later line gives `expected.size()` numbers.
class TableLineReader {
 public:
  enum class Line { kSkipped, kRow, kError };

  TableLineReader(std::string name, std::vector<std::string> expected)
      : name_(std::move(name)), expected_(std::move(expected)), values_(expected_.size()) {
    for (size_t i = 0; i < expected_.size(); ++i) header_text_ += (i ? "," : "") + expected_[i];
  }

  // `line` without its end; line_number 1-based, for messages.
  Line Read(const std::string& line, size_t line_number, std::string* error) {
    size_t first = 0;
    while (first < line.size() && IsBlank(line[first])) ++first;
    if (first == line.size() || line[first] == '#') return Line::kSkipped;
    where_ = name_ + ":" + std::to_string(line_number);
    const std::vector<Field> fields = SplitFields(line);
    if (!have_header_) {
      bool matches = fields.size() == expected_.size();
      for (size_t i = 0; matches && i < fields.size(); ++i) {
        std::string lower = fields[i].text;
        for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        matches = lower == expected_[i];
      }
      if (!matches) {
        *error = where_ + ": expected the header line '" + header_text_ + "', got " + Quote(line);
        return Line::kError;
      }
      have_header_ = true;
      return Line::kSkipped;
    }
    if (fields.size() != expected_.size()) {
      *error = where_ + ": expected " + std::to_string(expected_.size()) + " columns (" +
               header_text_ + "), got " + std::to_string(fields.size());
      return Line::kError;
    }
    for (size_t i = 0; i < fields.size(); ++i) {
      if (!ParseNumber(where_, expected_[i], fields[i], &values_[i], error)) return Line::kError;
    }
    ++rows_;
    return Line::kRow;
  }

  // End of input: false with *error when there was no header or no row.
  bool Finish(std::string* error) const {
    if (!have_header_) {
      *error = name_ + ": no samples (empty file; expected the header line '" + header_text_ + "')";
      return false;
    }
    if (rows_ == 0) {
      *error = name_ + ": no samples (only the header line)";
      return false;
    }
    return true;
  }

  const std::vector<double>& values() const { return values_; }
  const std::string& where() const { return where_; }
  size_t rows() const { return rows_; }

 private:
  std::string name_;
  std::vector<std::string> expected_;
  std::string header_text_;
  std::vector<double> values_;
  std::string where_;
  bool have_header_ = false;
  size_t rows_ = 0;
};

namespace {

// Walks the text line by line (TableLineReader); every row's numbers go to `on_row`.
template <typename OnRow>
bool ParseTable(const std::string& text, const std::string& name,
                const std::vector<std::string>& expected, OnRow on_row, size_t* rows,
                std::string* error) {
  TableLineReader reader(name, expected);
  size_t line_number = 0;
  size_t start = 0;
  std::string line;
  while (NextLine(text, &start, &line_number, &line)) {
    switch (reader.Read(line, line_number, error)) {
      case TableLineReader::Line::kError:
        return false;
      case TableLineReader::Line::kSkipped:
        break;
      case TableLineReader::Line::kRow:
        if (!on_row(reader.where(), reader.values(), error)) return false;
        break;
    }
  }
  *rows = reader.rows();
  return reader.Finish(error);
}

bool ReadWholeFile(const std::string& path, std::string* text, std::string* error) {
  errno = 0;
  std::ifstream file(path, std::ios::binary);
  if (!file) {
    *error = path + ": cannot open: " + std::strerror(errno);
    return false;
  }
  std::ostringstream buffer;
  buffer << file.rdbuf();
  if (file.bad()) {
    *error = path + ": read failed: " + std::strerror(errno);
    return false;
  }
  *text = buffer.str();
  return true;
}

// The ASL dataset layout (EuRoC, TUM-VI): a first line '#timestamp [ns],name [unit],...', rows
// of integer nanoseconds and numbers. The header's column names without their units, or empty
// when the text is not such a file.
std::vector<std::string> AslColumns(const std::string& text) {
  size_t start = 0, line_number = 0;
  std::string line;
  while (NextLine(text, &start, &line_number, &line)) {
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    std::vector<std::string> names;
    if (line.rfind("#timestamp", 0) != 0) return names;
    line.erase(0, 1);
    for (const Field& field : SplitFields(line)) {
      std::string name = field.text.substr(0, field.text.find('['));
      while (!name.empty() && IsBlank(name.back())) name.pop_back();
      names.push_back(name);
    }
    return names;
  }
  return {};
}

// The rows of an ASL CSV whose header (AslColumns) has `names.size()` columns: on_row(where,
// t_s, values of columns 1..) for each. Blank lines and later '#' lines are skipped.
template <typename OnRow>
bool ParseAslRows(const std::string& text, const std::string& name,
                  const std::vector<std::string>& names, OnRow on_row, std::string* error) {
  size_t line_number = 0, start = 0, rows = 0;
  bool header_seen = false;
  std::vector<double> values(names.size() - 1);
  std::string line;
  while (NextLine(text, &start, &line_number, &line)) {
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos) continue;
    if (line[first] == '#') {
      header_seen = true;
      continue;
    }
    const std::string where = name + ":" + std::to_string(line_number);
    const std::vector<Field> fields = SplitFields(line);
    if (fields.size() != names.size()) {
      *error = where + ": expected " + std::to_string(names.size()) +
               " columns as the header line says, got " + std::to_string(fields.size());
      return false;
    }
    double t_s = 0.0;
    if (!ParseNanosecondsAsSeconds(fields[0].text, &t_s)) {
      *error = where + ":" + std::to_string(fields[0].column) +
               ": column 'timestamp [ns]': expected integer nanoseconds, got " +
               Quote(fields[0].text);
      return false;
    }
    for (size_t i = 1; i < fields.size(); ++i) {
      if (!ParseNumber(where, names[i], fields[i], &values[i - 1], error)) return false;
    }
    if (!on_row(where, t_s, values, error)) return false;
    ++rows;
  }
  if (!header_seen || rows == 0) {
    *error = name + ": no samples (only the header line)";
    return false;
  }
  return true;
}

// Whether `names` (AslColumns) start with timestamp then columns with these prefixes
// (e.g. "w_", "w_", "w_", "a_", ...) and suffixes.
bool AslColumnsMatch(const std::vector<std::string>& names, const std::vector<std::string>& prefix,
                     const std::vector<std::string>& suffix) {
  if (names.size() < prefix.size() + 1 || names[0] != "timestamp") return false;
  for (size_t i = 0; i < prefix.size(); ++i) {
    const std::string& n = names[i + 1];
    if (n.rfind(prefix[i], 0) != 0) return false;
    if (!suffix.empty() &&
        (n.size() < suffix[i].size() ||
         n.compare(n.size() - suffix[i].size(), suffix[i].size(), suffix[i]) != 0)) {
      return false;
    }
  }
  return true;
}

bool ParseAslImu(const std::string& text, const std::string& name,
                 const std::vector<std::string>& names, ImuRecording* imu, std::string* error) {
  if (names.size() != 7 ||
      !AslColumnsMatch(names, {"w_", "w_", "w_", "a_", "a_", "a_"}, {"x", "y", "z", "x", "y", "z"})) {
    *error = name + ":1: an ASL CSV, but not an IMU one: expected the header "
                    "'#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
                    "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]'";
    return false;
  }
  ImuRecording parsed;
  parsed.source = name;
  auto on_row = [&](const std::string&, double t_s, const std::vector<double>& v, std::string*) {
    parsed.timestamp_s.push_back(t_s);
    parsed.gyro_rad_s.emplace_back(v[0], v[1], v[2]);
    parsed.accel_g.emplace_back(Eigen::Vector3d(v[3], v[4], v[5]) / kStandardGravityMS2);
    return true;
  };
  if (!ParseAslRows(text, name, names, on_row, error)) return false;
  *imu = std::move(parsed);
  return true;
}

// ASL ground truth (state_groundtruth_estimate0/data.csv, or any ASL pose file): timestamp,
// p_x, p_y, p_z, q_w, q_x, q_y, q_z, then anything.
bool ParseAslPoses(const std::string& text, const std::string& name,
                   const std::vector<std::string>& names, Trajectory* trajectory,
                   std::string* error) {
  if (!AslColumnsMatch(names, {"p_", "p_", "p_", "q_", "q_", "q_", "q_"},
                       {"x", "y", "z", "w", "x", "y", "z"})) {
    *error = name + ":1: an ASL CSV, but not a pose one: expected the header '#timestamp [ns], "
                    "p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
                    "q_RS_z [], ...'";
    return false;
  }
  Trajectory parsed;
  auto on_row = [&](const std::string& where, double t_s, const std::vector<double>& v,
                    std::string* err) {
    if (!parsed.timestamp_s.empty() && !(t_s > parsed.timestamp_s.back())) {
      *err = where + ": column 'timestamp': time is not after the previous row's";
      return false;
    }
    const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);  // q_RS: world <- sensor, w first
    if (!(q.norm() > 1e-6)) {
      *err = where + ": columns q_w..q_z: zero quaternion";
      return false;
    }
    parsed.timestamp_s.push_back(t_s);
    parsed.q_world_body.push_back(q.normalized());
    return true;
  };
  if (!ParseAslRows(text, name, names, on_row, error)) return false;
  *trajectory = std::move(parsed);
  return true;
}

}  // namespace

const std::vector<std::string>& ImuCsvColumns() {
  static const std::vector<std::string> columns = {"t", "gx", "gy", "gz", "ax", "ay", "az"};
  return columns;
}

bool ParseImuCsv(const std::string& text, const std::string& name, ImuRecording* imu,
                 std::string* error) {
  if (const std::vector<std::string> names = AslColumns(text); !names.empty()) {
    return ParseAslImu(text, name, names, imu, error);
  }
  ImuRecording parsed;
  parsed.source = name;
  auto on_row = [&](const std::string&, const std::vector<double>& v, std::string*) {
    parsed.timestamp_s.push_back(v[0]);
    parsed.gyro_rad_s.emplace_back(v[1], v[2], v[3]);
    parsed.accel_g.emplace_back(Eigen::Vector3d(v[4], v[5], v[6]) / kStandardGravityMS2);
    return true;
  };
  size_t rows = 0;
  if (!ParseTable(text, name, ImuCsvColumns(), on_row, &rows, error)) return false;
  *imu = std::move(parsed);
  return true;
}

ImuCsvLineReader::ImuCsvLineReader(const std::string& name)
    : table_(std::make_unique<TableLineReader>(name, ImuCsvColumns())), name_(name) {}

ImuCsvLineReader::~ImuCsvLineReader() = default;

bool ImuCsvLineReader::Read(std::string line, bool* sample, double* t_s,
                            Eigen::Vector3d* gyro_rad_s, Eigen::Vector3d* accel_g,
                            std::string* error) {
  ++line_number_;
  CleanLine(line_number_, &line);
  *sample = false;
  // The whole-file reader takes a first line '#timestamp...' for the ASL layout (AslColumns);
  // the stream reads our layout only, and says so rather than skip it as a comment.
  if (!content_seen_ && line.find_first_not_of(" \t") != std::string::npos) {
    content_seen_ = true;
    if (line.rfind("#timestamp", 0) == 0) {
      *error = name_ + ":" + std::to_string(line_number_) +
               ": an ASL CSV ('#timestamp [ns],...'): a stream is read in the "
               "t,gx,gy,gz,ax,ay,az layout (give an ASL file itself as --imu=FILE)";
      return false;
    }
  }
  switch (table_->Read(line, line_number_, error)) {
    case TableLineReader::Line::kError:
      return false;
    case TableLineReader::Line::kSkipped:
      return true;
    case TableLineReader::Line::kRow:
      break;
  }
  const std::vector<double>& v = table_->values();
  *t_s = v[0];
  *gyro_rad_s = Eigen::Vector3d(v[1], v[2], v[3]);
  *accel_g = Eigen::Vector3d(v[4], v[5], v[6]) / kStandardGravityMS2;
  *sample = true;
  return true;
}

bool ImuCsvLineReader::Finish(std::string* error) const { return table_->Finish(error); }

bool ReadImuCsv(const std::string& path, ImuRecording* imu, std::string* error) {
  std::string text;
  return ReadWholeFile(path, &text, error) && ParseImuCsv(text, path, imu, error);
}

namespace {

// The name of the TrajectoryCsvFormat other than kQuaternion whose header is the text's first
// line that is not blank or a comment (spaces and case ignored); "" if none.
std::string OtherTrajectoryFormat(const std::string& text) {
  size_t start = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  while (start < text.size()) {
    size_t newline = text.find('\n', start);
    if (newline == std::string::npos) newline = text.size();
    std::string line;
    for (size_t i = start; i < newline; ++i) {
      const unsigned char c = static_cast<unsigned char>(text[i]);
      if (!std::isspace(c)) line += static_cast<char>(std::tolower(c));
    }
    start = newline + 1;
    if (line.empty() || line[0] == '#') continue;
    for (const FormatName& entry : kFormatNames) {
      if (entry.format != TrajectoryCsvFormat::kQuaternion && line == entry.header) {
        return entry.name;
      }
    }
    return "";
  }
  return "";
}

// The first line that is neither blank nor a comment (for choosing a layout by its header).
std::string FirstContentLine(const std::string& text) {
  size_t start = 0;
  while (start < text.size()) {
    size_t newline = text.find('\n', start);
    if (newline == std::string::npos) newline = text.size();
    const std::string line = text.substr(start, newline - start);
    start = newline + 1;
    const size_t first = line.find_first_not_of(" \t\r\xEF\xBB\xBF");
    if (first == std::string::npos || line[first] == '#') continue;
    return line;
  }
  return "";
}

}  // namespace

bool ParseTrajectoryCsv(const std::string& text, const std::string& name, Trajectory* trajectory,
                        std::string* error) {
  if (const std::vector<std::string> names = AslColumns(text); !names.empty()) {
    return ParseAslPoses(text, name, names, trajectory, error);
  }
  Trajectory parsed;
  std::vector<std::string> columns = {"t", "qw", "qx", "qy", "qz"};
  // solve_trajectory --uncertainty appends two columns; the header says which layout it is.
  const bool with_sigmas = FirstContentLine(text).find("tilt_sigma_deg") != std::string::npos;
  if (with_sigmas) {
    columns.push_back("tilt_sigma_deg");
    columns.push_back("heading_sigma_deg");
  }
  auto on_row = [&](const std::string& where, const std::vector<double>& v, std::string* err) {
    if (!parsed.timestamp_s.empty() && !(v[0] > parsed.timestamp_s.back())) {
      char buffer[128];
      std::snprintf(buffer, sizeof(buffer), ": column 't': time %.9f s is not after %.9f s", v[0],
                    parsed.timestamp_s.back());
      *err = where + buffer;
      return false;
    }
    const Eigen::Quaterniond q(v[1], v[2], v[3], v[4]);  // w first in files
    const double norm = q.norm();
    if (!(norm > 1e-9) || !std::isfinite(norm)) {
      char quaternion[160];
      std::snprintf(quaternion, sizeof(quaternion), ": quaternion (%.6g, %.6g, %.6g, %.6g) %s",
                    v[1], v[2], v[3], v[4],
                    std::isfinite(norm) ? "has zero norm" : "has no finite norm");
      *err = where + quaternion;
      return false;
    }
    if (with_sigmas) {
      if (!(v[5] >= 0) || !(v[6] >= 0)) {
        *err = where + ": tilt_sigma_deg and heading_sigma_deg must be >= 0";
        return false;
      }
      parsed.tilt_sigma_rad.push_back(v[5] * kDegToRad);
      parsed.heading_sigma_rad.push_back(v[6] * kDegToRad);
    }
    parsed.timestamp_s.push_back(v[0]);
    parsed.q_world_body.push_back(q.normalized());
    return true;
  };
  size_t rows = 0;
  if (!ParseTable(text, name, columns, on_row, &rows, error)) {
    const std::string format = OtherTrajectoryFormat(text);
    if (!format.empty()) {
      *error = name + ": a trajectory in the " + format +
               " layout; only quaternion CSV (t,qw,qx,qy,qz) is read "
               "(write it with solve_trajectory --format=quaternion)";
    }
    return false;
  }
  *trajectory = std::move(parsed);
  return true;
}

bool ReadTrajectoryCsv(const std::string& path, Trajectory* trajectory, std::string* error) {
  std::string text;
  return ReadWholeFile(path, &text, error) && ParseTrajectoryCsv(text, path, trajectory, error);
}

bool WriteTrajectoryCsv(const std::string& path, const Trajectory& trajectory, std::string* error) {
  return WriteTrajectoryCsv(path, trajectory, TrajectoryCsvFormat::kQuaternion, error);
}

namespace {

// %.9f whatever the locale (snprintf would write a decimal comma under de_DE).
void AppendFixed9(double value, std::string* out) {
  char buffer[64];
  const std::to_chars_result result =
      std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::fixed, 9);
  out->append(buffer, result.ptr);
}

}  // namespace

const char* TrajectoryCsvFormatName(TrajectoryCsvFormat format) {
  for (const FormatName& entry : kFormatNames) {
    if (entry.format == format) return entry.name;
  }
  return "unknown";
}

bool ParseTrajectoryCsvFormat(const std::string& name, TrajectoryCsvFormat* format) {
  for (const FormatName& entry : kFormatNames) {
    if (name == entry.name) {
      *format = entry.format;
      return true;
    }
  }
  return false;
}

std::string TrajectoryCsvText(const Trajectory& trajectory, TrajectoryCsvFormat format) {
  std::string out;
  const bool sigmas = trajectory.HasSigmas();
  for (const FormatName& entry : kFormatNames) {
    if (entry.format == format) {
      out = std::string(entry.header) + (sigmas ? ",tilt_sigma_deg,heading_sigma_deg" : "") + "\n";
    }
  }
  out.reserve(out.size() + trajectory.size() * 120);
  const size_t rows = std::min(trajectory.size(), trajectory.q_world_body.size());
  for (size_t k = 0; k < rows; ++k) {
    const Eigen::Quaterniond& q = trajectory.q_world_body[k];
    AppendFixed9(trajectory.timestamp_s[k], &out);
    switch (format) {
      case TrajectoryCsvFormat::kQuaternion:
        for (const double value : {q.w(), q.x(), q.y(), q.z()}) {
          out += ',';
          AppendFixed9(value, &out);
        }
        break;
      case TrajectoryCsvFormat::kEulerZyxDeg: {
        const Eigen::Vector3d rpy_deg = RollPitchYaw(q) * kRadToDeg;
        for (int i = 0; i < 3; ++i) {
          out += ',';
          AppendFixed9(rpy_deg[i], &out);
        }
        break;
      }
      case TrajectoryCsvFormat::kRotationMatrix: {
        const Eigen::Matrix3d r_world_body = q.normalized().toRotationMatrix();
        for (int row = 0; row < 3; ++row) {
          for (int col = 0; col < 3; ++col) {
            out += ',';
            AppendFixed9(r_world_body(row, col), &out);
          }
        }
        break;
      }
    }
    if (sigmas) {
      out += ',';
      AppendFixed9(trajectory.tilt_sigma_rad[k] * kRadToDeg, &out);
      out += ',';
      AppendFixed9(trajectory.heading_sigma_rad[k] * kRadToDeg, &out);
    }
    out += '\n';
  }
  return out;
}

bool WriteTrajectoryCsv(const std::string& path, const Trajectory& trajectory,
                        TrajectoryCsvFormat format, std::string* error) {
  if (trajectory.q_world_body.size() != trajectory.timestamp_s.size()) {
    *error = path + ": trajectory has " + std::to_string(trajectory.timestamp_s.size()) +
             " timestamps but " + std::to_string(trajectory.q_world_body.size()) + " quaternions";
    return false;
  }
  return WriteFileAtomically(path, TrajectoryCsvText(trajectory, format), error);
}

bool WriteImuCsv(const std::string& path, const ImuRecording& imu, std::string* error) {
  if (imu.gyro_rad_s.size() != imu.size() || imu.accel_g.size() != imu.size()) {
    *error = path + ": IMU recording has inconsistent sizes";
    return false;
  }
  std::string out = "t,gx,gy,gz,ax,ay,az\n";
  char line[320];
  for (size_t k = 0; k < imu.size(); ++k) {
    const Eigen::Vector3d& w = imu.gyro_rad_s[k];
    const Eigen::Vector3d a = imu.accel_g[k] * kStandardGravityMS2;
    std::snprintf(line, sizeof(line), "%.9f,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g\n",
                  imu.timestamp_s[k], w.x(), w.y(), w.z(), a.x(), a.y(), a.z());
    out += line;
  }
  return WriteFileAtomically(path, out, error);
}

}  // namespace orientrack
