file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
orientrack_library(orientrack_stitch SOURCES ${sources}
                   DEPS orientrack_io orientrack_manifold ${OpenCV_LIBS})
target_include_directories(orientrack_stitch SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# The per-pixel loops use sqrt in vectorisable loops: errno must not be set for them.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/warp.cc ${CMAKE_CURRENT_SOURCE_DIR}/simulator.cc
                            PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
