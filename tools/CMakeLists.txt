# Command-line tools: they parse flags and call the libraries. orientrack_tools holds what only
# tools share: exit statuses and failure messages (cli.h), flag parsing, the Ctrl-C handler.
orientrack_library(orientrack_tools SOURCES camera_flags.cc flagfiles.cc interrupt.cc output_paths.cc
                   DEPS orientrack_core gflags glog::glog Eigen3::Eigen)

function(orientrack_cli name)
  orientrack_tool(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE orientrack_tools ${ARGN})
endfunction()

orientrack_cli(calibrate_imu orientrack_io orientrack_estimator)
target_compile_definitions(calibrate_imu PRIVATE ORIENTRACK_VERSION="${PROJECT_VERSION}")
orientrack_cli(solve_trajectory orientrack_io orientrack_estimator orientrack_vision)
target_sources(solve_trajectory PRIVATE online_solve.cc)
orientrack_cli(evaluate_trajectory orientrack_io orientrack_eval orientrack_estimator)
orientrack_cli(render_camera_frames orientrack_io orientrack_stitch)
orientrack_cli(stitch_panorama orientrack_io orientrack_stitch)
orientrack_cli(simulate_imu orientrack_io)
