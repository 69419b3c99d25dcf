// PNG plots of trajectories, errors and solver costs, drawn by the `gnuplot` program.
//
// Each function writes its data and a script to a private temporary folder, runs gnuplot there
// (no shell: the program is started directly, so paths and titles need no shell quoting) and
// copies the picture onto `png_path` atomically. Terminal: pngcairo when this gnuplot has it,
// else png (Debian's gnuplot-nox may lack cairo). False with *error when gnuplot is missing or
// fails, or when there is nothing to draw.
#ifndef ORIENTRACK_EVAL_PLOTS_H_
#define ORIENTRACK_EVAL_PLOTS_H_

#include <Eigen/Core>
#include <string>
#include <vector>

namespace orientrack {

struct PlotOptions {
  std::string title;    // top of the figure; empty for none
  int width_px = 1200;  // picture size; must be in [64, 8192]
  int height_px = 900;
  std::string gnuplot_binary = "gnuplot";  // looked up on PATH unless it contains a '/'
};

// One trajectory as roll, pitch, yaw (RollPitchYaw of q_world_body, ZYX) in degrees.
struct RollPitchYawSeries {
  std::string label;  // legend entry, e.g. "estimate" or "VICON"
  std::vector<double> timestamp_s;
  std::vector<Eigen::Vector3d> rpy_deg;
};

// One solver's cost per iteration (iteration 0 = the initial cost).
struct CostSeries {
  std::string label;  // legend entry, e.g. the back-end's name
  std::vector<double> costs;
};

// Three stacked panels (roll, pitch, yaw) against time since the earliest sample, every series
// overlaid. Lines break at gaps in time and where an angle wraps around +-180 deg.
[[nodiscard]] bool PlotRollPitchYaw(const std::vector<RollPitchYawSeries>& series,
                                    const PlotOptions& options, const std::string& png_path,
                                    std::string* error);

// Total, inclination and heading error [deg] against time since the first sample.
// The vectors are parallel (as ErrorSeries holds them).
[[nodiscard]] bool PlotErrorOverTime(const std::vector<double>& timestamp_s,
                                     const std::vector<double>& total_error_deg,
                                     const std::vector<double>& inclination_error_deg,
                                     const std::vector<double>& heading_error_deg,
                                     const PlotOptions& options, const std::string& png_path,
                                     std::string* error);

// Cost against iteration, log y axis (linear when some cost is <= 0). Non-finite costs are left
// out.
[[nodiscard]] bool PlotCostPerIteration(const std::vector<CostSeries>& series,
                                        const PlotOptions& options, const std::string& png_path,
                                        std::string* error);

// True when `gnuplot_binary` runs (gnuplot --version succeeds).
bool GnuplotAvailable(const std::string& gnuplot_binary = "gnuplot");

}  // namespace orientrack

#endif  // ORIENTRACK_EVAL_PLOTS_H_
