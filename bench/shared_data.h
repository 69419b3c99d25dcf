// What the benches share: where the shared recordings are and how to list them.
#ifndef ORIENTRACK_BENCH_SHARED_DATA_H_
#define ORIENTRACK_BENCH_SHARED_DATA_H_

#include <algorithm>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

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

}  // namespace orientrack

#endif  // ORIENTRACK_BENCH_SHARED_DATA_H_
