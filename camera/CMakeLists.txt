# The camera: its models (projection and lens distortion), calibration files, the checks of a
# recording against its model, and the frame simulator. Used by stitch/, vision/, the tools and
# Python alike.
orientrack_library(orientrack_camera
                   SOURCES camera_calibration.cc camera_model.cc recording_checks.cc simulator.cc
                   DEPS orientrack_core ${OpenCV_LIBS} glog::glog yaml-cpp)
target_include_directories(orientrack_camera SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# The per-pixel loops use sqrt in vectorisable loops: errno must not be set for them.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/simulator.cc
                            PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
