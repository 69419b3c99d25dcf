# Header-only: one functor per header; the estimator instantiates them.
add_library(orientrack_residuals INTERFACE)
target_include_directories(orientrack_residuals INTERFACE ${CMAKE_SOURCE_DIR})
target_link_libraries(orientrack_residuals INTERFACE orientrack_manifold Ceres::ceres)
