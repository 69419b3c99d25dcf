orientrack_library(orientrack_stitch
                   SOURCES multiband.cc panorama_geometry.cc quality.cc report_json.cc stitcher.cc
                           warp.cc
                   DEPS orientrack_core orientrack_camera ${OpenCV_LIBS} glog::glog)
target_include_directories(orientrack_stitch SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# The per-pixel loops use sqrt in vectorisable loops: errno must not be set for them.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/warp.cc
                            PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
