#include "eval/plots.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/atomic_file.h"
#include "core/option_error.h"

extern char** environ;

namespace orientrack {
namespace {

constexpr char kPngMagic[] = "\x89PNG\r\n\x1a\n";
constexpr size_t kPngMagicSize = 8;
constexpr int kMinSizePx = 64;
constexpr int kMaxSizePx = 8192;
// A time step this many times the series' median step starts a new line segment.
constexpr double kGapFactor = 10.0;

// A private folder for the data and script, removed with everything in it on destruction.
class TempFolder {
 public:
  ~TempFolder() {
    if (!path_.empty()) {
      std::error_code ignored;
      std::filesystem::remove_all(path_, ignored);
    }
  }
  bool Create(std::string* error) {
    const char* tmpdir = std::getenv("TMPDIR");
    std::string pattern = (tmpdir != nullptr && tmpdir[0] != '\0') ? tmpdir : "/tmp";
    pattern += "/orientrack_plot.XXXXXX";
    std::vector<char> buffer(pattern.begin(), pattern.end());
    buffer.push_back('\0');
    if (mkdtemp(buffer.data()) == nullptr) {
      *error = "cannot create a temporary folder from '" + pattern + "': " + std::strerror(errno);
      return false;
    }
    path_ = buffer.data();
    return true;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Text as a gnuplot single-quoted string: only the quote itself is special (doubled). Line breaks
// would end the command, so they become spaces.
std::string GnuplotQuote(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'') {
      out += "''";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out += c;
    }
  }
  out += "'";
  return out;
}

std::string FormatNumber(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%.10g", value);
  return buffer;
}

bool WriteTextFile(const std::string& path, const std::string& text, std::string* error) {
  std::ofstream stream(path, std::ios::binary | std::ios::trunc);
  stream << text;
  stream.close();
  if (!stream) {
    *error = path + ": cannot write";
    return false;
  }
  return true;
}

std::string TailOfFile(const std::string& path, size_t max_chars) {
  std::ifstream stream(path, std::ios::binary);
  std::stringstream buffer;
  buffer << stream.rdbuf();
  std::string text = buffer.str();
  if (text.size() > max_chars) text = "..." + text.substr(text.size() - max_chars);
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  std::replace(text.begin(), text.end(), '\n', ' ');
  return text;
}

// Runs `binary args...` with stdin from /dev/null and stdout+stderr into log_path. Returns the
// exit status, or -1 with *error when it could not be started or did not exit normally.
int RunProgram(const std::string& binary, const std::vector<std::string>& args,
               const std::string& log_path, std::string* error) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<std::string> argv_storage;
  argv_storage.push_back(binary);
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& arg : argv_storage) argv.push_back(arg.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawn_status =
      posix_spawnp(&pid, binary.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawn_status != 0) {
    *error =
        "cannot run '" + binary + "': " + std::strerror(spawn_status) +
        (spawn_status == ENOENT ? " (is gnuplot installed? Debian: apt-get install gnuplot-nox)"
                                : "");
    return -1;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      *error = "waiting for '" + binary + "' failed: " + std::strerror(errno);
      return -1;
    }
  }
  if (!WIFEXITED(status)) {
    *error = "'" + binary + "' was killed by signal " +
             std::to_string(WIFSIGNALED(status) ? WTERMSIG(status) : 0);
    return -1;
  }
  return WEXITSTATUS(status);
}

bool ValidateOptions(const PlotOptions& options, std::string* error) {
  for (const auto& [name, value] : {std::pair<const char*, int>{"width_px", options.width_px},
                                    std::pair<const char*, int>{"height_px", options.height_px}}) {
    if (value < kMinSizePx || value > kMaxSizePx) {
      return FailOption(
          "PlotOptions", name, value,
          "must be in [" + std::to_string(kMinSizePx) + ", " + std::to_string(kMaxSizePx) + "]",
          error);
    }
  }
  if (options.gnuplot_binary.empty()) {
    *error = "PlotOptions: gnuplot_binary is empty";
    return false;
  }
  return true;
}

// The script's opening: terminal, output file (inside the temporary folder) and title.
std::string ScriptPreamble(const PlotOptions& options, const std::string& output_path) {
  const std::string size =
      std::to_string(options.width_px) + "," + std::to_string(options.height_px);
  std::string script;
  script += "set encoding utf8\n";
  script += "if (strstrt(' '.GPVAL_TERMINALS.' ', ' pngcairo ') > 0) {\n";
  script += "  set terminal pngcairo size " + size + " noenhanced font ',10'\n";
  script += "} else {\n";
  script += "  set terminal png size " + size + " noenhanced\n";
  script += "}\n";
  script += "set output " + GnuplotQuote(output_path) + "\n";
  script += "set grid\n";
  script += "set key outside right top\n";
  return script;
}

// Writes the script, runs gnuplot on it, checks the picture and moves it onto png_path.
bool RenderScript(const TempFolder& folder, const std::string& script, const PlotOptions& options,
                  const std::string& output_path, const std::string& png_path, std::string* error) {
  const std::string script_path = folder.path() + "/plot.gp";
  const std::string log_path = folder.path() + "/gnuplot.log";
  if (!WriteTextFile(script_path, script, error)) return false;
  const int status = RunProgram(options.gnuplot_binary, {script_path}, log_path, error);
  if (status < 0) return false;
  if (status != 0) {
    *error = "gnuplot failed (exit status " + std::to_string(status) + ") drawing " + png_path +
             ": " + TailOfFile(log_path, 400);
    return false;
  }
  std::ifstream stream(output_path, std::ios::binary);
  std::stringstream buffer;
  buffer << stream.rdbuf();
  const std::string png = buffer.str();
  if (png.size() < kPngMagicSize || png.compare(0, kPngMagicSize, kPngMagic, kPngMagicSize) != 0) {
    *error = "gnuplot wrote no PNG picture for " + png_path + ": " + TailOfFile(log_path, 400);
    return false;
  }
  return WriteFileAtomically(png_path, png, error);
}

double MedianStep(const std::vector<double>& timestamp_s) {
  std::vector<double> steps;
  for (size_t k = 1; k < timestamp_s.size(); ++k) {
    const double step = timestamp_s[k] - timestamp_s[k - 1];
    if (std::isfinite(step) && step > 0.0) steps.push_back(step);
  }
  if (steps.empty()) return 0.0;
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  return steps[steps.size() / 2];
}

// The origin of the time axis: options.time_origin_s, else the earliest sample.
double TimeOrigin(const PlotOptions& options, double earliest_s) {
  return std::isfinite(options.time_origin_s) ? options.time_origin_s : earliest_s;
}

std::string TimeLabel(const PlotOptions& options) {
  return "set xlabel " + GnuplotQuote("time since the " + options.time_origin_name + " [s]") + "\n";
}

// Rows "t value...", a blank line (gnuplot: lift the pen) at time gaps and, for the columns in
// `wrapping`, where consecutive values jump by more than 180 (an angle wrapping around).
std::string DataRows(const std::vector<double>& timestamp_s, double t0_s,
                     const std::vector<const std::vector<double>*>& columns, bool wrapping) {
  const double gap_s = kGapFactor * MedianStep(timestamp_s);
  std::string text;
  bool have_previous = false;
  size_t previous = 0;
  for (size_t k = 0; k < timestamp_s.size(); ++k) {
    if (!std::isfinite(timestamp_s[k])) continue;
    bool all_finite = true;
    for (const auto* column : columns) all_finite = all_finite && std::isfinite((*column)[k]);
    if (!all_finite) {
      if (have_previous) text += "\n";
      have_previous = false;
      continue;
    }
    if (have_previous) {
      bool split = gap_s > 0.0 && timestamp_s[k] - timestamp_s[previous] > gap_s;
      for (const auto* column : columns) {
        split = split || (wrapping && std::abs((*column)[k] - (*column)[previous]) > 180.0);
      }
      if (split) text += "\n";
    }
    text += FormatNumber(timestamp_s[k] - t0_s);
    for (const auto* column : columns) text += " " + FormatNumber((*column)[k]);
    text += "\n";
    have_previous = true;
    previous = k;
  }
  return text;
}

}  // namespace

std::vector<double> UnwrapAnglesDeg(const std::vector<double>& angle_deg) {
  std::vector<double> unwrapped = angle_deg;
  bool have_previous = false;
  double previous_raw = 0.0, previous_unwrapped = 0.0;
  for (double& value : unwrapped) {
    if (!std::isfinite(value)) continue;
    if (have_previous) {
      double step = std::remainder(value - previous_raw, 360.0);
      if (step <= -180.0) step += 360.0;
      previous_raw = value;
      value = previous_unwrapped + step;
    } else {
      previous_raw = value;
    }
    previous_unwrapped = value;
    have_previous = true;
  }
  return unwrapped;
}

bool GnuplotAvailable(const std::string& gnuplot_binary) {
  TempFolder folder;
  std::string error;
  if (!folder.Create(&error)) return false;
  return RunProgram(gnuplot_binary, {"--version"}, folder.path() + "/version.log", &error) == 0;
}

bool PlotRollPitchYaw(const std::vector<RollPitchYawSeries>& series, const PlotOptions& options,
                      const std::string& png_path, std::string* error) {
  if (!ValidateOptions(options, error)) return false;
  double t0_s = std::numeric_limits<double>::infinity();
  size_t drawn = 0;
  for (const RollPitchYawSeries& one : series) {
    if (one.timestamp_s.size() != one.rpy_deg.size()) {
      *error = "roll/pitch/yaw series '" + one.label + "' has " +
               std::to_string(one.timestamp_s.size()) + " timestamps but " +
               std::to_string(one.rpy_deg.size()) + " angles";
      return false;
    }
    if (!one.timestamp_s.empty()) {
      t0_s = std::min(t0_s, *std::min_element(one.timestamp_s.begin(), one.timestamp_s.end()));
      ++drawn;
    }
  }
  if (drawn == 0 || !std::isfinite(t0_s)) {
    *error = "nothing to plot in " + png_path + ": every roll/pitch/yaw series is empty";
    return false;
  }
  TempFolder folder;
  if (!folder.Create(error)) return false;

  t0_s = TimeOrigin(options, t0_s);
  const char* kAngleNames[3] = {"roll", "pitch", "yaw"};
  // files[axis] holds one data file per non-empty series.
  std::vector<std::vector<std::pair<std::string, std::string>>> files(3);
  // Roll and yaw span +-180 deg: unwrapped (pitch stays within +-90). Each series is unwrapped
  // on its own, then moved by whole turns to start within 180 deg of the first series, so that
  // estimate and truth are drawn on the same branch.
  std::array<double, 3> first_start_deg{};
  std::array<bool, 3> have_start{};
  for (size_t s = 0; s < series.size(); ++s) {
    const RollPitchYawSeries& one = series[s];
    if (one.timestamp_s.empty()) continue;
    for (int axis = 0; axis < 3; ++axis) {
      std::vector<double> angle_deg(one.rpy_deg.size());
      for (size_t k = 0; k < one.rpy_deg.size(); ++k) angle_deg[k] = one.rpy_deg[k][axis];
      const bool unwrap = axis != 1;
      if (unwrap) {
        angle_deg = UnwrapAnglesDeg(angle_deg);
        const auto first = std::find_if(angle_deg.begin(), angle_deg.end(),
                                        [](double a) { return std::isfinite(a); });
        if (first != angle_deg.end()) {
          if (!have_start[axis]) {
            first_start_deg[axis] = *first;
            have_start[axis] = true;
          } else {
            const double turns = std::round((first_start_deg[axis] - *first) / 360.0);
            for (double& a : angle_deg) a += 360.0 * turns;
          }
        }
      }
      const std::string path =
          folder.path() + "/series" + std::to_string(s) + "_" + kAngleNames[axis] + ".dat";
      if (!WriteTextFile(path, DataRows(one.timestamp_s, t0_s, {&angle_deg}, !unwrap), error)) {
        return false;
      }
      files[axis].emplace_back(path, one.label);
    }
  }

  const std::string output_path = folder.path() + "/out.png";
  std::string script = ScriptPreamble(options, output_path);
  script += "set multiplot layout 3,1";
  if (!options.title.empty()) script += " title " + GnuplotQuote(options.title);
  script += "\n";
  for (int axis = 0; axis < 3; ++axis) {
    script += "set ylabel " +
              GnuplotQuote(std::string(kAngleNames[axis]) + (axis != 1 ? " (unwrapped)" : "") +
                           " [deg]") +
              "\n";
    script += axis == 2 ? TimeLabel(options) : "unset xlabel\n";
    script += "plot ";
    for (size_t f = 0; f < files[axis].size(); ++f) {
      if (f > 0) script += ", ";
      script += GnuplotQuote(files[axis][f].first) + " using 1:2 with lines lw 1.5 title " +
                GnuplotQuote(files[axis][f].second);
    }
    script += "\n";
  }
  script += "unset multiplot\n";
  return RenderScript(folder, script, options, output_path, png_path, error);
}

bool PlotErrorOverTime(const std::vector<double>& timestamp_s,
                       const std::vector<double>& total_error_deg,
                       const std::vector<double>& inclination_error_deg,
                       const std::vector<double>& heading_error_deg, const PlotOptions& options,
                       const std::string& png_path, std::string* error) {
  if (!ValidateOptions(options, error)) return false;
  if (total_error_deg.size() != timestamp_s.size() ||
      inclination_error_deg.size() != timestamp_s.size() ||
      heading_error_deg.size() != timestamp_s.size()) {
    *error = "error series: " + std::to_string(timestamp_s.size()) + " timestamps but " +
             std::to_string(total_error_deg.size()) + " total, " +
             std::to_string(inclination_error_deg.size()) + " inclination and " +
             std::to_string(heading_error_deg.size()) + " heading errors";
    return false;
  }
  if (timestamp_s.empty()) {
    *error = "nothing to plot in " + png_path + ": the error series is empty";
    return false;
  }
  TempFolder folder;
  if (!folder.Create(error)) return false;
  const double t0_s =
      TimeOrigin(options, *std::min_element(timestamp_s.begin(), timestamp_s.end()));
  const std::string data_path = folder.path() + "/error.dat";
  if (!WriteTextFile(
          data_path,
          DataRows(timestamp_s, t0_s,
                   {&total_error_deg, &inclination_error_deg, &heading_error_deg}, false),
          error)) {
    return false;
  }
  const std::string output_path = folder.path() + "/out.png";
  std::string script = ScriptPreamble(options, output_path);
  if (!options.title.empty()) script += "set title " + GnuplotQuote(options.title) + "\n";
  script += TimeLabel(options);
  script += "set ylabel 'orientation error [deg]'\n";
  // Below the plot: the legend's words (the heading error's sign) would squeeze it from the side.
  script += "set key outside below maxrows 1\nset bmargin 6\n";
  const std::string data = GnuplotQuote(data_path);
  script += "plot " + data +
            " using 1:2 with lines lw 1.5 title 'total (heading offset removed)', " + data +
            " using 1:3 with lines lw 1.5 title 'inclination', " + data +
            " using 1:4 with lines lw 1.5 title "
            "'heading error (estimate - truth, about world z; offset removed)'\n";
  return RenderScript(folder, script, options, output_path, png_path, error);
}

bool PlotCostPerIteration(const std::vector<CostSeries>& series, const PlotOptions& options,
                          const std::string& png_path, std::string* error) {
  if (!ValidateOptions(options, error)) return false;
  TempFolder folder;
  if (!folder.Create(error)) return false;
  bool all_positive = true;
  std::vector<std::pair<std::string, std::string>> files;
  for (size_t s = 0; s < series.size(); ++s) {
    const std::vector<double>& costs = series[s].costs;
    const auto first =
        std::find_if(costs.begin(), costs.end(), [](double cost) { return std::isfinite(cost); });
    if (first == costs.end()) continue;
    const double initial = *first;
    const double scale = initial > 0.0 ? 1.0 / initial : 1.0;
    std::string text;
    for (size_t k = 0; k < costs.size(); ++k) {
      if (!std::isfinite(costs[k])) continue;
      const double relative = costs[k] * scale;
      all_positive = all_positive && relative > 0.0;
      text += std::to_string(k) + " " + FormatNumber(relative) + "\n";
    }
    const std::string path = folder.path() + "/cost" + std::to_string(s) + ".dat";
    if (!WriteTextFile(path, text, error)) return false;
    char initial_text[64];
    std::snprintf(initial_text, sizeof(initial_text),
                  initial > 0.0 ? " (initial %.3e)" : " (initial %.3e, not scaled)", initial);
    files.emplace_back(path, series[s].label + initial_text);
  }
  if (files.empty()) {
    *error = "nothing to plot in " + png_path + ": no finite cost in any series";
    return false;
  }
  const std::string output_path = folder.path() + "/out.png";
  std::string script = ScriptPreamble(options, output_path);
  if (!options.title.empty()) script += "set title " + GnuplotQuote(options.title) + "\n";
  script += "set xlabel 'iteration'\n";
  // Inside on the right, half-way down, boxed: the series start at 1 (top left) and fall, so
  // that corner of the plot is the emptiest; a key outside the plot took a third of its width.
  script += "set key inside right center box opaque\n";
  if (all_positive) {
    script += "set logscale y\n";
    script += "set format y '%.1e'\n";
    script += "set ylabel 'cost / initial cost (log scale)'\n";
  } else {
    script += "set ylabel 'cost / initial cost'\n";
  }
  script += "plot ";
  for (size_t f = 0; f < files.size(); ++f) {
    if (f > 0) script += ", ";
    script += GnuplotQuote(files[f].first) + " using 1:2 with linespoints lw 1.5 title " +
              GnuplotQuote(files[f].second);
  }
  script += "\n";
  return RenderScript(folder, script, options, output_path, png_path, error);
}

}  // namespace orientrack
