// What the benches share: where the shared recordings are, how to list and load them.
#ifndef ORIENTRACK_BENCH_SHARED_DATA_H_
#define ORIENTRACK_BENCH_SHARED_DATA_H_

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "core/calibration.h"
#include "core/recordings.h"
#include "estimator/estimator_options.h"
#include "io/load.h"
#include "tools/cli.h"

namespace orientrack {

// The BROAD trials (.mat files) of data_dir/broad, sorted by name; empty when there are none.
inline std::vector<std::string> ListBroadTrials(const std::string& data_dir) {
  std::vector<std::string> trials;
  std::error_code ignored;
  for (const auto& entry : std::filesystem::directory_iterator(data_dir + "/broad", ignored)) {
    if (entry.path().extension() == ".mat") trials.push_back(entry.path().string());
  }
  std::sort(trials.begin(), trials.end());
  return trials;
}

// A shared recording with its ground truth, loaded as the tools load it (sensor "auto").
struct BenchRecording {
  std::string dataset;  // "ece" or "broad"
  std::string name;     // imuRawN, or the BROAD trial's file stem
  std::string path;     // the IMU file
  ImuRecording imu;
  CalibrationReport calibration;
  GroundTruth truth;
};

// datasets: comma list of "ece" (ece276a/imuRawN.p with viconRotN.p for N in ece_recordings, a
// comma list) and "broad" (every trial of broad/, ground truth in the same file).
inline bool LoadBenchRecordings(const std::string& data_dir, const std::string& datasets,
                                const std::string& ece_recordings,
                                std::vector<BenchRecording>* recordings, std::string* error) {
  for (const std::string& dataset : SplitCommaList(datasets)) {
    std::vector<std::pair<std::string, std::pair<std::string, std::string>>> files;
    if (dataset == "ece") {
      for (const std::string& n : SplitCommaList(ece_recordings)) {
        files.push_back({"imuRaw" + n,
                         {data_dir + "/ece276a/imuRaw" + n + ".p",
                          data_dir + "/ece276a/viconRot" + n + ".p"}});
      }
    } else if (dataset == "broad") {
      for (const std::string& path : ListBroadTrials(data_dir)) {
        files.push_back({std::filesystem::path(path).stem().string(), {path, path}});
      }
    } else {
      *error = "--datasets: unknown dataset '" + dataset + "' (ece or broad)";
      return false;
    }
    for (const auto& [name, paths] : files) {
      BenchRecording recording;
      recording.dataset = dataset;
      recording.name = name;
      recording.path = paths.first;
      if (!LoadImu(paths.first, "auto", StaticDetectorOptions(), &recording.imu,
                   &recording.calibration, error) ||
          !LoadGroundTruth(paths.second, &recording.truth, error)) {
        return false;
      }
      recordings->push_back(std::move(recording));
    }
  }
  return true;
}

// The paired one-standard-error rule over `candidates` candidates scored on `rows`
// (total(c, r): candidate c's error on recording r): the first candidate (the simplest, by the
// caller's order) whose per-recording excess over the candidate with the lowest mean has a mean
// within one standard error of that excess. Pairing by recording measures only the difference
// between candidates (recordings differ from each other far more than candidates on one).
template <typename Total>
size_t PairedOneSeChoice(size_t candidates, const std::vector<size_t>& rows, const Total& total) {
  size_t best = 0;
  double best_sum = 0.0;
  for (size_t c = 0; c < candidates; ++c) {
    double sum = 0.0;
    for (const size_t r : rows) sum += total(c, r);
    if (c == 0 || sum < best_sum) {
      best_sum = sum;
      best = c;
    }
  }
  const double n = static_cast<double>(rows.size());
  for (size_t c = 0; c < candidates; ++c) {
    double sum = 0.0, sum_sq = 0.0;
    for (const size_t r : rows) {
      const double excess = total(c, r) - total(best, r);
      sum += excess;
      sum_sq += excess * excess;
    }
    const double mean = sum / n;
    const double variance = n > 1 ? std::max(0.0, (sum_sq - n * mean * mean) / (n - 1)) : 0.0;
    if (mean <= std::sqrt(variance / n)) return c;
  }
  return best;
}

// A bench's --estimator_options: "field=value,..." with numbers or names (accel_model=direction),
// laid over the sensor preset's by MakeEstimatorOptions.
inline bool ParseEstimatorOptionsFlag(const std::string& text, NamedOptionValues* values,
                                      std::string* error) {
  for (size_t begin = 0; begin < text.size();) {
    const size_t end = std::min(text.find(',', begin), text.size());
    const std::string setting = text.substr(begin, end - begin);
    const size_t equals = setting.find('=');
    if (equals == std::string::npos) {
      *error = "--estimator_options: '" + setting + "' is not field=value";
      return false;
    }
    double value = 0.0;
    const std::string name = setting.substr(0, equals), value_text = setting.substr(equals + 1);
    if (ParseDouble(value_text, &value) == NumberParse::kOk) {
      values->emplace_back(name, value);
    } else {
      values->emplace_back(name, value_text);
    }
    begin = end + 1;
  }
  return true;
}

}  // namespace orientrack

#endif  // ORIENTRACK_BENCH_SHARED_DATA_H_
