orientrack_library(orientrack_estimator
                   SOURCES camera_anchor.cc ceres_solve.cc estimator.cc estimator_options.cc online_estimator.cc
                           preintegration.cc visual_inertial_problem.cc
                           solve_summary.cc
                           device_calibration.cc rotation_averaging.cc time_offset_search.cc trajectory_problem.cc
                           gyro_error_check.cc uncertainty.cc
                   DEPS orientrack_core orientrack_manifold orientrack_residuals Ceres::ceres)
