orientrack_library(orientrack_estimator
                   SOURCES estimator.cc estimator_options.cc preintegration.cc solve_summary.cc
                   DEPS orientrack_core orientrack_manifold orientrack_residuals Ceres::ceres)
