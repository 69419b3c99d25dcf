// online_bench: the online estimator (estimator/online_estimator.h) against the batch and
// against a filter one could run instead, on the shared recordings with truth.
//
// Per recording: the batch (EstimateTrajectory, the preset's defaults); the online estimator at
// each lag of --lags (rows final once lag_s old; lag 0 is causal); a Mahony-type complementary
// filter written here as a baseline (gyro plus a proportional-integral correction towards the
// accelerometer's gravity direction, the same input; its gains chosen by leave-one-recording-out
// among --mahony_kp). Figures: total / inclination (eval/metrics, degrees RMSE), mean and worst
// recording; us per sample amortised (all processing after reading); window update p50 / p99.
// The window length is chosen among --window_s by leave-one-recording-out on the lag-0 total with
// the paired one-standard-error rule (the shortest window, the cheapest, whose excess over the
// best on the other recordings is within one standard error; in-sample and leave-one-out
// printed). Resident memory is measured over an hour of simulated data (--memory_hours): it must
// stay flat. Every online figure comes from the samples fed one at a
// time, as a stream would give them.
//
//   build/bin/online_bench [--datasets=ece,broad] [--lags=0,0.2,1,5] [--window_s=1,2,4]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "bench/shared_data.h"
#include "core/imu_simulator.h"
#include "core/quaternion.h"
#include "estimator/estimator.h"
#include "estimator/online_estimator.h"
#include "eval/metrics.h"
#include "tools/cli.h"
#include "tools/tool_flags.h"

DEFINE_string(datasets, "ece,broad", "Comma-separated: ece (ece276a recordings 1-9), broad.");
DEFINE_string(ece_recordings, "1,2,3,4,5,6,7,8,9", "ECE recordings with VICON.");
DEFINE_string(data_dir, ORIENTRACK_SHARED_DATA_DIR, "Shared data folder.");
DEFINE_string(lags, "0,0.2,1,5", "Lags to run [s].");
DEFINE_string(window_s, "0.6,1,2,4", "Candidate window lengths [s] (chosen by leave-one-out).");
DEFINE_string(mahony_kp, "0.05,0.1,0.3,1,3", "Candidate Mahony proportional gains [1/s].");
DEFINE_int32(max_iterations, 1, "Levenberg-Marquardt iterations per window update.");
DEFINE_int32(nodes_per_update, 0,
             "New nodes between window solves (0: OnlineOptions' automatic choice, by the lag).");
DEFINE_bool(estimate_gyro_errors, false, "Estimate the gyro errors in the window.");
DEFINE_bool(hold_batch_gyro_errors, false,
            "Hold the gyro errors at the batch solve's own (the per-log fit the check kept, "
            "else the device's): what no causal estimate can know before the log ends, the "
            "bound on learning them online.");
DEFINE_string(estimator_options, "",
              "Estimator fields over each sensor preset's, field=value,... (numbers or names), "
              "for the batch and the online estimator alike.");
DEFINE_double(max_us_per_sample, 1.5, "Speed budget: windows whose lag-0 or lag-1 s time on the "
              "longest recording exceeds it are left out of the budgeted choice [us/sample].");
DEFINE_double(memory_hours, 1.0, "Hours of simulated data fed to measure resident memory (0: "
              "skip).");

namespace orientrack {
namespace {

constexpr char kTool[] = "online_bench";
using Clock = std::chrono::steady_clock;

struct Score {
  double total = 0.0, inclination = 0.0;
  double us_per_sample = 0.0;
  double p50_ms = 0.0, p99_ms = 0.0;
};

bool Evaluate(const BenchRecording& r, const Trajectory& trajectory, Score* score,
              std::string* error) {
  ErrorFigures figures;
  if (!EvaluateTrajectory(trajectory, r.truth, &figures, error)) {
    *error = r.name + ": " + *error;
    return false;
  }
  score->total = figures.total_deg;
  score->inclination = figures.inclination_deg;
  return true;
}

// The sensor preset's options with --estimator_options over them.
bool Defaults(const BenchRecording& r, EstimatorOptions* options, std::string* error) {
  NamedOptionValues values;
  return ParseEstimatorOptionsFlag(FLAGS_estimator_options, &values, error) &&
         MakeEstimatorOptions(r.calibration.sensor, r.calibration.static_period.found, values,
                              options, error);
}

bool RunOnline(const BenchRecording& r, const OnlineOptions& online,
               const Eigen::Matrix<double, 9, 1>* held_theta, Score* score, std::string* error) {
  EstimatorOptions options;
  if (!Defaults(r, &options, error)) return false;
  if (held_theta != nullptr) {
    options.model.gyro_error_check_mean.assign(held_theta->data(), held_theta->data() + 9);
  }
  OnlineEstimator estimator(options, online);
  Trajectory rows;
  rows.timestamp_s.reserve(r.imu.size());
  rows.q_world_body.reserve(r.imu.size());
  const auto start = Clock::now();
  for (size_t i = 0; i < r.imu.size(); ++i) {
    if (!estimator.Add(r.imu.timestamp_s[i], r.imu.gyro_rad_s[i], r.imu.accel_g[i], &rows, error)) {
      return false;
    }
  }
  if (!estimator.Finish(&rows, error)) return false;
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  score->us_per_sample = 1e6 * seconds / static_cast<double>(r.imu.size());
  score->p50_ms = estimator.UpdatePercentileMs(50);
  score->p99_ms = estimator.UpdatePercentileMs(99);
  return Evaluate(r, rows, score, error);
}

// Mahony's complementary filter (Mahony, Hamel, Pflimlin 2008, explicit complementary filter):
// q' = q * Exp((w - b + kp e) dt), b' = b - ki e dt, e = a_meas x a_predicted (unit vectors,
// body frame). ki = kp^2 / 10 (a critically damped bias loop for the rates used here).
Trajectory Mahony(const ImuRecording& imu, double kp) {
  const double ki = kp * kp / 10.0;
  Trajectory out;
  out.timestamp_s = imu.timestamp_s;
  out.q_world_body.resize(imu.size());
  Eigen::Quaterniond q = TiltFromAccelerometer(imu.accel_g[0]);
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  out.q_world_body[0] = q;
  for (size_t i = 1; i < imu.size(); ++i) {
    const double dt_s = imu.timestamp_s[i] - imu.timestamp_s[i - 1];
    Eigen::Vector3d correction = Eigen::Vector3d::Zero();
    const double norm = imu.accel_g[i].norm();
    if (norm > 1e-6) {
      const Eigen::Vector3d up_predicted = q.conjugate() * Eigen::Vector3d::UnitZ();
      correction = (imu.accel_g[i] / norm).cross(up_predicted);
    }
    bias -= ki * correction * dt_s;
    q = (q * Exp<double>((imu.gyro_rad_s[i] - bias + kp * correction) * dt_s)).normalized();
    out.q_world_body[i] = q;
  }
  return out;
}

bool ParseList(const std::string& flag, const std::string& text, bool allow_zero,
               std::vector<double>* values, std::string* error) {
  for (const std::string& part : SplitCommaList(text)) {
    double value = 0.0;
    if (ParseDouble(part, &value) != NumberParse::kOk || value < 0 || (!allow_zero && value == 0)) {
      *error = "--" + flag + "=" + text + ": expected a comma list of numbers " +
               (allow_zero ? ">= 0" : "> 0");
      return false;
    }
    values->push_back(value);
  }
  if (values->empty()) {
    *error = "--" + flag + ": empty";
    return false;
  }
  return true;
}

double Mean(const std::vector<double>& values) {
  double sum = 0.0;
  for (const double v : values) sum += v;
  return values.empty() ? 0.0 : sum / static_cast<double>(values.size());
}

// The paired one-standard-error rule (bench/shared_data.h) over by_candidate[c][r].
size_t WindowChoice(const std::vector<std::vector<double>>& by_candidate,
                    const std::vector<size_t>& rows) {
  return PairedOneSeChoice(by_candidate.size(), rows,
                           [&](size_t c, size_t r) { return by_candidate[c][r]; });
}

// For each recording, the candidate chosen on the others by the paired one-standard-error rule.
std::vector<size_t> LeaveOneOutChoice(const std::vector<std::vector<double>>& by_candidate) {
  const size_t n = by_candidate.front().size();
  std::vector<size_t> choice(n, 0);
  for (size_t held = 0; held < n; ++held) {
    std::vector<size_t> others;
    for (size_t i = 0; i < n; ++i) {
      if (i != held) others.push_back(i);
    }
    choice[held] = WindowChoice(by_candidate, others);
  }
  return choice;
}

// Resident set size [MiB] (/proc/self/status VmRSS; 0 where there is none).
double ResidentMiB() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;
  }
  return 0.0;
}

// An hour (hours) of a periodic motion at 286 Hz fed through the online estimator, rows dropped
// as they come: resident memory every ten minutes of data.
bool MemoryOverTime(double hours, std::string* error) {
  Trajectory minute;  // returns to its start after 60 s: the minute repeats seamlessly
  for (double t = 0.0; t <= 60.0 + 1e-9; t += 0.002) {
    const double w = 2.0 * M_PI * t;
    minute.timestamp_s.push_back(t);
    minute.q_world_body.push_back(Exp<double>(Eigen::Vector3d(
        0.5 * std::sin(w / 10.0), 0.4 * std::sin(w / 15.0), 1.2 * std::sin(w / 20.0))));
  }
  ImuSimulationOptions simulation;
  simulation.rate_hz = 286.0;
  simulation.gyro_noise_rad_s_sqrt_hz = 0.001;
  simulation.accel_noise_m_s2_sqrt_hz = 0.01;
  ImuRecording imu;
  if (!SimulateImu(minute, simulation, &imu, error)) return false;
  imu.timestamp_s.pop_back();  // the next minute starts there
  imu.gyro_rad_s.pop_back();
  imu.accel_g.pop_back();
  OnlineEstimator estimator(EstimatorOptions::ForSensor("broad", true), OnlineOptions());
  Trajectory rows;
  std::printf("\n== resident memory, %.1f h of simulated data at 286 Hz, lag 0 ==\n", hours);
  std::printf("%10s %12s %14s\n", "data [min]", "RSS [MiB]", "us/sample");
  const int minutes = static_cast<int>(std::lround(60.0 * hours));
  const auto start = Clock::now();
  for (int m = 0; m <= minutes; ++m) {
    if (m % 10 == 0) {
      const double s = std::chrono::duration<double>(Clock::now() - start).count();
      std::printf("%10d %12.1f %14.2f\n", m, ResidentMiB(),
                  m > 0 ? 1e6 * s / (static_cast<double>(m) * static_cast<double>(imu.size()))
                        : 0.0);
      std::fflush(stdout);
    }
    if (m == minutes) break;
    for (size_t i = 0; i < imu.size(); ++i) {
      if (!estimator.Add(60.0 * m + imu.timestamp_s[i], imu.gyro_rad_s[i], imu.accel_g[i], &rows,
                         error)) {
        return false;
      }
      rows.timestamp_s.clear();
      rows.q_world_body.clear();
    }
  }
  return true;
}

void PrintSummary(const char* method, const std::vector<Score>& scores,
                  const std::vector<std::string>& names, bool timing) {
  std::vector<double> total, inclination, us, p50, p99;
  size_t worst = 0;
  for (size_t i = 0; i < scores.size(); ++i) {
    total.push_back(scores[i].total);
    inclination.push_back(scores[i].inclination);
    us.push_back(scores[i].us_per_sample);
    p50.push_back(scores[i].p50_ms);
    p99.push_back(scores[i].p99_ms);
    if (scores[i].total > scores[worst].total) worst = i;
  }
  std::printf("%-28s %7.3f / %5.3f   %-22s %6.2f", method, Mean(total), Mean(inclination),
              (names[worst] + ": " + std::to_string(scores[worst].total).substr(0, 5)).c_str(),
              timing ? Mean(us) : 0.0);
  if (timing && scores.front().p99_ms > 0) {
    std::printf("   %6.3f / %6.3f", Mean(p50), *std::max_element(p99.begin(), p99.end()));
  }
  std::printf("\n");
}

int Run() {
  std::string error;
  std::vector<double> lags, windows, gains;
  if (!ParseList("lags", FLAGS_lags, true, &lags, &error) ||
      !ParseList("window_s", FLAGS_window_s, false, &windows, &error) ||
      !ParseList("mahony_kp", FLAGS_mahony_kp, false, &gains, &error)) {
    return Fail(kTool, error);
  }
  std::sort(windows.begin(), windows.end());  // the simplest (shortest) first
  std::vector<BenchRecording> recordings;
  if (!LoadBenchRecordings(FLAGS_data_dir, FLAGS_datasets, FLAGS_ece_recordings, &recordings,
                           &error)) {
    return Fail(kTool, error);
  }
  std::map<std::string, std::vector<size_t>> by_dataset;
  for (size_t r = 0; r < recordings.size(); ++r) by_dataset[recordings[r].dataset].push_back(r);
  for (const auto& [dataset, members] : by_dataset) {
    const size_t n = members.size();
    std::vector<std::string> names;
    for (const size_t m : members) names.push_back(recordings[m].name);
    std::fprintf(stderr, "%s: %zu recordings\n", dataset.c_str(), n);
    // Batch.
    std::vector<Score> batch(n);
    std::vector<Eigen::Matrix<double, 9, 1>> batch_theta(n);
    for (size_t i = 0; i < n; ++i) {
      const BenchRecording& r = recordings[members[i]];
      EstimatorResult result;
      const auto start = Clock::now();
      EstimatorOptions options;
      if (!Defaults(r, &options, &error) || !EstimateTrajectory(r.imu, options, &result, &error)) {
        return Fail(kTool, error);
      }
      batch_theta[i] = result.gyro_error_theta;
      batch[i].us_per_sample = 1e6 * std::chrono::duration<double>(Clock::now() - start).count() /
                               static_cast<double>(r.imu.size());
      if (!Evaluate(r, result.trajectory, &batch[i], &error)) return Fail(kTool, error);
    }
    // Mahony, gains by leave-one-out.
    std::vector<std::vector<Score>> mahony(gains.size(), std::vector<Score>(n));
    std::vector<std::vector<double>> mahony_total(gains.size(), std::vector<double>(n));
    for (size_t g = 0; g < gains.size(); ++g) {
      for (size_t i = 0; i < n; ++i) {
        const BenchRecording& r = recordings[members[i]];
        const auto start = Clock::now();
        const Trajectory trajectory = Mahony(r.imu, gains[g]);
        mahony[g][i].us_per_sample =
            1e6 * std::chrono::duration<double>(Clock::now() - start).count() /
            static_cast<double>(r.imu.size());
        if (!Evaluate(r, trajectory, &mahony[g][i], &error)) return Fail(kTool, error);
        mahony_total[g][i] = mahony[g][i].total;
      }
    }
    // Online: every lag for every window candidate.
    std::map<std::pair<size_t, size_t>, std::vector<Score>> online;  // (window, lag)
    for (size_t w = 0; w < windows.size(); ++w) {
      for (size_t l = 0; l < lags.size(); ++l) {
        std::vector<Score>& scores = online[{w, l}];
        scores.resize(n);
        for (size_t i = 0; i < n; ++i) {
          OnlineOptions options;
          options.lag_s = lags[l];
          options.window_s = windows[w];
          options.max_iterations = FLAGS_max_iterations;
          options.nodes_per_update = FLAGS_nodes_per_update;
          options.estimate_gyro_errors = FLAGS_estimate_gyro_errors;
          if (!RunOnline(recordings[members[i]], options,
                         FLAGS_hold_batch_gyro_errors ? &batch_theta[i] : nullptr, &scores[i],
                         &error)) {
            return Fail(kTool, recordings[members[i]].name + ": " + error);
          }
        }
        std::fprintf(stderr, "  window %.2f s lag %.2f s: %.3f deg\n", windows[w], lags[l],
                     scores.empty() ? 0.0 : scores[0].total);
      }
    }
    std::printf("\n== %s: %zu recordings ==\n", dataset.c_str(), n);
    std::printf("%-28s %-17s   %-22s %6s   %s\n", "method", "total / incl", "worst", "us/smp",
                "update p50 / p99 ms");
    PrintSummary("batch", batch, names, true);
    for (size_t g = 0; g < gains.size(); ++g) {
      PrintSummary(("mahony kp " + std::to_string(gains[g]).substr(0, 5)).c_str(), mahony[g],
                   names, true);
    }
    {
      const std::vector<size_t> choice = LeaveOneOutChoice(mahony_total);
      std::vector<Score> loo(n);
      for (size_t i = 0; i < n; ++i) loo[i] = mahony[choice[i]][i];
      PrintSummary("mahony kp leave-one-out", loo, names, true);
    }
    for (size_t w = 0; w < windows.size(); ++w) {
      for (size_t l = 0; l < lags.size(); ++l) {
        char label[64];
        std::snprintf(label, sizeof(label), "online w %.1f s lag %.1f s", windows[w], lags[l]);
        PrintSummary(label, online[{w, l}], names, true);
      }
    }
    // Window by leave-one-out on the lag-0 total (the first lag when 0 is not run).
    std::vector<std::vector<double>> window_total(windows.size(), std::vector<double>(n));
    for (size_t w = 0; w < windows.size(); ++w) {
      for (size_t i = 0; i < n; ++i) window_total[w][i] = online[{w, 0}][i].total;
    }
    const std::vector<size_t> choice = LeaveOneOutChoice(window_total);
    for (size_t l = 0; l < lags.size(); ++l) {
      std::vector<Score> loo(n);
      for (size_t i = 0; i < n; ++i) loo[i] = online[{choice[i], l}][i];
      char label[64];
      std::snprintf(label, sizeof(label), "online LOO window lag %.1f s", lags[l]);
      PrintSummary(label, loo, names, true);
    }
    std::printf("per recording (total deg): batch");
    for (size_t l = 0; l < lags.size(); ++l) std::printf(", lag %.1f", lags[l]);
    std::printf(" (leave-one-out window)\n");
    for (size_t i = 0; i < n; ++i) {
      std::printf("  %-36s %6.3f", names[i].c_str(), batch[i].total);
      for (size_t l = 0; l < lags.size(); ++l) std::printf(" %6.3f", online[{choice[i], l}][i].total);
      std::printf("   window %.1f s\n", windows[choice[i]]);
    }
    size_t longest = 0;
    for (size_t i = 0; i < n; ++i) {
      if (recordings[members[i]].imu.size() > recordings[members[longest]].imu.size()) longest = i;
    }
    const size_t all_rows = n;
    std::vector<size_t> every(all_rows);
    for (size_t i = 0; i < n; ++i) every[i] = i;
    const size_t in_sample = WindowChoice(window_total, every);
    std::printf("window chosen on all %zu recordings: %.1f s\n", n, windows[in_sample]);
    std::printf("longest recording %s (%zu samples), window %.1f s:", names[longest].c_str(),
                recordings[members[longest]].imu.size(), windows[in_sample]);
    for (size_t l = 0; l < lags.size(); ++l) {
      const Score& score = online[{in_sample, l}][longest];
      std::printf("  lag %.1f s %.2f us/sample (p99 %.3f ms)", lags[l], score.us_per_sample,
                  score.p99_ms);
    }
    std::printf("\n");
    // The choice again among the windows within the speed budget on the longest recording.
    std::vector<size_t> within;
    for (size_t w = 0; w < windows.size(); ++w) {
      bool fast = true;
      for (size_t l = 0; l < lags.size(); ++l) {
        if (lags[l] <= 1.0 && online[{w, l}][longest].us_per_sample > FLAGS_max_us_per_sample) {
          fast = false;
        }
      }
      if (fast) within.push_back(w);
    }
    if (within.empty()) {
      std::printf("no window within %.2f us/sample at lags <= 1 s on %s\n",
                  FLAGS_max_us_per_sample, names[longest].c_str());
    } else {
      std::vector<std::vector<double>> budget_total;
      for (const size_t w : within) budget_total.push_back(window_total[w]);
      const std::vector<size_t> budget_choice = LeaveOneOutChoice(budget_total);
      const size_t budget_in_sample = within[WindowChoice(budget_total, every)];
      std::printf("within %.2f us/sample: window chosen on all %zu recordings %.1f s\n",
                  FLAGS_max_us_per_sample, n, windows[budget_in_sample]);
      for (size_t l = 0; l < lags.size(); ++l) {
        std::vector<Score> loo(n);
        for (size_t i = 0; i < n; ++i) loo[i] = online[{within[budget_choice[i]], l}][i];
        char label[64];
        std::snprintf(label, sizeof(label), "budget LOO window lag %.1f s", lags[l]);
        PrintSummary(label, loo, names, true);
      }
    }
  }
  if (FLAGS_memory_hours > 0 && !MemoryOverTime(FLAGS_memory_hours, &error)) {
    return Fail(kTool, error);
  }
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags("online_bench",
                             "online_bench [--datasets=ece,broad] [--lags=0,0.2,1,5] "
                             "[--window_s=1,2,4]\n"
                             "The online estimator against the batch and a Mahony filter.",
                             "/bench/", &argc, &argv);
  return orientrack::RunTool("online_bench", [] { return orientrack::Run(); });
}
