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
#include <limits>
#include <string>
#include <vector>

namespace orientrack {

struct PlotOptions {
  std::string title;    // top of the figure; empty for none
  int width_px = 1200;  // picture size; must be in [64, 8192]
  int height_px = 900;
  std::string gnuplot_binary = "gnuplot";  // looked up on PATH unless it contains a '/'
  // Time axes count seconds from this instant [s], so that every plot of one run shares an origin
  // (evaluate_trajectory: the first IMU sample). NaN: the earliest sample of the plot.
  double time_origin_s = std::numeric_limits<double>::quiet_NaN();
  // The x label reads "time since the <time_origin_name> [s]".
  std::string time_origin_name = "first sample";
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

// Three stacked panels (roll, pitch, yaw) against time (PlotOptions::time_origin_s), every series
// overlaid. Yaw is unwrapped (continuous past +-180 deg, each series starting in (-180, 180]);
// roll lines break where it wraps around +-180 deg. Lines break at gaps in time.
[[nodiscard]] bool PlotRollPitchYaw(const std::vector<RollPitchYawSeries>& series,
                                    const PlotOptions& options, const std::string& png_path,
                                    std::string* error);

// Total, inclination and heading error [deg] against time (PlotOptions::time_origin_s). The
// heading error is signed: estimate minus truth, about world z (the twist of
// q_est * q_gt^-1), as the legend says. The vectors are parallel (as ErrorSeries holds them).
[[nodiscard]] bool PlotErrorOverTime(const std::vector<double>& timestamp_s,
                                     const std::vector<double>& total_error_deg,
                                     const std::vector<double>& inclination_error_deg,
                                     const std::vector<double>& heading_error_deg,
                                     const PlotOptions& options, const std::string& png_path,
                                     std::string* error);

// Cost against iteration, each series divided by its own initial cost (its first finite one), so
// that back-ends with different cost functions share one axis; the legend gives each initial
// cost. Log y axis (linear when some cost is <= 0; a series whose initial cost is <= 0 is drawn
// unscaled). Non-finite costs are left out.
[[nodiscard]] bool PlotCostPerIteration(const std::vector<CostSeries>& series,
                                        const PlotOptions& options, const std::string& png_path,
                                        std::string* error);

// Angles [deg] made continuous: each step between finite values taken the shortest way round
// (in (-180, 180]), the first finite value kept. Non-finite values stay as they are and do not
// break the unwrapping.
std::vector<double> UnwrapAnglesDeg(const std::vector<double>& angle_deg);

// True when `gnuplot_binary` runs (gnuplot --version succeeds).
bool GnuplotAvailable(const std::string& gnuplot_binary = "gnuplot");

}  // namespace orientrack

#endif  // ORIENTRACK_EVAL_PLOTS_H_
