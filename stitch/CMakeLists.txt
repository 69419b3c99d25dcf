orientrack_library(orientrack_stitch
                   SOURCES camera_calibration.cc camera_frames.cc camera_model.cc multiband.cc panorama_geometry.cc
                           quality.cc report_json.cc simulator.cc stitcher.cc
                           warp.cc
                   DEPS orientrack_core ${OpenCV_LIBS} glog::glog yaml-cpp)
target_include_directories(orientrack_stitch SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# The per-pixel loops use sqrt in vectorisable loops: errno must not be set for them.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/warp.cc ${CMAKE_CURRENT_SOURCE_DIR}/simulator.cc
                            PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
