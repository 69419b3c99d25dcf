file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
orientrack_library(orientrack_stitch SOURCES ${sources}
                   DEPS orientrack_io orientrack_manifold ${OpenCV_LIBS})
target_include_directories(orientrack_stitch SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
